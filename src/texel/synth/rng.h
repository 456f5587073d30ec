#pragma once
// Reproducible random numbers for the synthesiser. std::mt19937_64's output sequence is fixed by
// the standard, but std::normal_distribution and friends are not, so uniforms and normals are
// derived here (Box-Muller) and the bytes of a synthetic dataset depend on the seed alone.
#include <cmath>
#include <cstdint>
#include <random>

namespace texel::synth {

// SplitMix64 finaliser: derives independent stream seeds from (seed, purpose, index), so the
// noise of scan k does not change when the number of scans or test views changes.
inline uint64_t derive_seed(uint64_t seed, uint64_t purpose, uint64_t index = 0) {
  uint64_t z = seed ^ (purpose * 0x9E3779B97F4A7C15ull) ^ (index * 0xBF58476D1CE4E5B9ull + 0x94D049BB133111EBull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal by Box-Muller; the second value of each pair is kept for the next call.
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    const double a = 2.0 * 3.14159265358979323846 * u2;
    spare_ = r * std::sin(a);
    has_spare_ = true;
    return r * std::cos(a);
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0;
  bool has_spare_ = false;
};

}  // namespace texel::synth
