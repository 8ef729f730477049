// tests/cpp/fuzz_rng.hpp: the random source of the fuzz drivers (fuzz_controller.cpp,
// fuzz_chain.cpp): splitmix64, the same sequence on every platform and standard library.
#pragma once

#include <cmath>
#include <cstdint>

namespace rac_test {

struct Rng {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  double range(double a, double b) { return a + (b - a) * uniform(); }
  double log_range(double a, double b) { return std::exp(range(std::log(a), std::log(b))); }
  int pick(int n) { return static_cast<int>(next() % static_cast<std::uint64_t>(n)); }
  bool coin(double p = 0.5) { return uniform() < p; }
};

}  // namespace rac_test
