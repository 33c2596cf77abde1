#pragma once
/// Seeded, platform-independent random numbers. std::uniform_real_distribution is
/// implementation-defined, so draws are mapped by hand to keep runs reproducible
/// across standard libraries.
#include <cstdint>
#include <random>

namespace armada {

/// SplitMix64 finaliser: decorrelates seeds derived from (seed, stream ids).
constexpr std::uint64_t mix_seed(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

/// A stream seed for (seed, a, b): independent streams per follower and per field.
constexpr std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t a, std::uint64_t b = 0) {
  return mix_seed(mix_seed(mix_seed(seed) ^ a) ^ b);
}

class rng {
public:
  explicit rng(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1) with 53 random bits.
  double uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  /// Uniform in the open interval (lo, hi) when lo < hi (the endpoints are never drawn).
  double uniform(double lo, double hi) {
    double u;
    do { u = uniform01(); } while (u == 0.0);
    return lo + (hi - lo) * u;
  }
  std::uint64_t next() { return engine_(); }

private:
  std::mt19937_64 engine_;
};

}  // namespace armada
