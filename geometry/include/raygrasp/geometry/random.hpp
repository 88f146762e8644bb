#pragma once
// The one random stream of raygrasp: splitmix64 (Steele, Lea & Flood, OOPSLA 2014) with uniform
// and normal draws computed here, so a seed gives the same numbers with every compiler and
// standard library (the standard library's distributions differ between implementations).

#include <cstdint>

namespace raygrasp {

class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  double uniform();  ///< [0, 1)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  double normal();   ///< standard normal (Box-Muller)
  int index(int n);  ///< uniform in [0, n)

 private:
  std::uint64_t state_;
};

}  // namespace raygrasp
