#pragma once
// kSanitizedBuild: true in the AddressSanitizer tree (make test-asan), where code runs ~10x slower.
// Tests with heavy workloads shrink there (fewer candidates, a smaller scene) instead of skipping,
// so every code path still runs under the sanitizers within CI's time budget.

namespace raygrasp::test {

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kSanitizedBuild = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kSanitizedBuild = true;
#else
inline constexpr bool kSanitizedBuild = false;
#endif
#else
inline constexpr bool kSanitizedBuild = false;
#endif

}  // namespace raygrasp::test
