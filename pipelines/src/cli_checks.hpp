#pragma once
// Internal: the one validator every command uses for its count and size options (--candidates,
// --threads, --trials, --max-candidates, --seed, ...), so that a negative, fractional, hex or
// out-of-range value is a usage error (exit 2) naming the option, whatever command it is on.
// CLI11's own conversion is too lenient for counts: strtoull turns "-1" into 2^64 - 1 and base-0
// parsing reads "010" as 8.

#include <CLI/CLI.hpp>
#include <cstdint>

namespace raygrasp::cli {

/// Accepts a plain decimal whole number (digits only, an optional leading '+') in [lo, hi].
CLI::Validator countIn(std::uint64_t lo, std::uint64_t hi);

/// countIn(0, 2^53 - 1): a seed that JSON outputs carry exactly.
CLI::Validator seedValue();

}  // namespace raygrasp::cli
