#pragma once
/// @file
/// Counter-based random numbers for sensor models.
///
/// Every draw is a pure function of (key, counter): RandomBits(key, n) is the
/// n-th output of the splitmix64 generator (Steele, Lea and Flood, "Fast
/// splittable pseudorandom number generators", OOPSLA 2014) started at `key`,
/// computed directly. So a sensor needs no generator state in its context, a
/// frame can be split over threads without changing a bit of its output, and
/// the same seed gives the same numbers on every platform (unlike <random>'s
/// distributions, whose algorithms are implementation-defined).
///
/// Gaussians come from the inverse normal CDF of a uniform in (0, 1) by
/// Acklam's rational approximation (relative error < 1.2e-9 over the whole
/// range; one division in the central 95 %, a log and a sqrt in the tails).

#include <cmath>
#include <cstdint>

namespace spinner::systems {

/// splitmix64's output function (a bijective 64-bit mixer).
inline std::uint64_t MixBits(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

/// A stream key from a user seed and a stream identifier (e.g. one per
/// sensor and per noise source): distinct (seed, stream) pairs give unrelated streams.
inline std::uint64_t StreamKey(std::uint64_t seed, std::uint64_t stream) {
  return MixBits(MixBits(seed + 0x632BE59BD9B4E019ull) ^ (stream * 0x9E3779B97F4A7C15ull + 0xD1B54A32D192ED03ull));
}

/// The counter-th 64-bit draw of stream `key`.
inline std::uint64_t RandomBits(std::uint64_t key, std::uint64_t counter) {
  return MixBits(key + (counter + 1) * 0x9E3779B97F4A7C15ull);
}

/// Uniform in [0, 1) from the top 53 bits.
inline double UniformFromBits(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

/// Uniform in the open interval (0, 1).
inline double OpenUniformFromBits(std::uint64_t bits) {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}

/// The standard normal quantile Phi^-1(p) for p in (0, 1) (Acklam).
double InverseNormalCdf(double p);

/// A standard normal draw from 64 random bits.
inline double GaussianFromBits(std::uint64_t bits) { return InverseNormalCdf(OpenUniformFromBits(bits)); }

namespace internal {
/// Phi^-1 on a uniform grid of kNormalTableSize + 1 nodes over [kNormalTableLo, 1 - kNormalTableLo].
constexpr int kNormalTableSize = 2048;
constexpr double kNormalTableLo = 1.0 / 64.0;
extern const float* const kNormalTable;
}  // namespace internal

/// A standard normal draw from 32 random bits, for high-rate noise (LiDAR
/// ranges): Phi^-1 interpolated linearly in a table over the central 97 % of
/// probability (error < 4e-5 sigma), Acklam's approximation in the tails;
/// the uniform has 32 bits, so draws reach 6.2 sigma. Cheaper than
/// GaussianFromBits (a table lookup instead of Acklam's approximation, but in the tails).
inline float FastGaussianFromBits32(std::uint32_t bits) {
  const double p = (static_cast<double>(bits) + 0.5) * 0x1.0p-32;
  constexpr double lo = internal::kNormalTableLo, hi = 1.0 - internal::kNormalTableLo;
  if (p <= lo || p >= hi) return static_cast<float>(InverseNormalCdf(p));
  const double x = (p - lo) * (internal::kNormalTableSize / (hi - lo));
  const int i = static_cast<int>(x);
  const float f = static_cast<float>(x - i);
  const float* t = internal::kNormalTable;
  return t[i] + f * (t[i + 1] - t[i]);
}

}  // namespace spinner::systems
