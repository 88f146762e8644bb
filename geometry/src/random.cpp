#include "raygrasp/geometry/random.hpp"

#include <algorithm>
#include <cmath>

#include "raygrasp/geometry/error.hpp"
#include "raygrasp/geometry/math.hpp"

namespace raygrasp {

std::uint64_t SplitMix64::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double SplitMix64::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

double SplitMix64::normal() {
  const double u1 = 1.0 - uniform();  // (0, 1]
  const double u2 = uniform();
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

int SplitMix64::index(int n) {
  RAYGRASP_CHECK(n > 0, "index() needs n > 0");
  return std::min(n - 1, static_cast<int>(uniform() * n));
}

}  // namespace raygrasp
