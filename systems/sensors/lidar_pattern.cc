// The Lidar's non-repetitive scan pattern: the beam direction of every pulse (see lidar.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/sensors/lidar_pattern.h"

namespace spinner::systems {

namespace internal {

namespace {

/// sin and cos of 2 pi t, t >= 0 in turns: the nearest quarter turn k, then
/// polynomials (Taylor to the 9th and 10th power, error < 1e-8) on the rest,
/// |a| <= pi / 4, and the quadrant's swap and signs. Branch-free, so loops of
/// it vectorize.
inline void SinCosTurns(float t, float* s, float* c) {
  const float x4 = 4.0f * t;
  const int k = static_cast<int>(x4 + 0.5f);
  const float a = (x4 - static_cast<float>(k)) * 1.57079632679489662f;
  const float a2 = a * a;
  const float sa = a * (1.0f + a2 * (-1.0f / 6 + a2 * (1.0f / 120 + a2 * (-1.0f / 5040 + a2 * (1.0f / 362880)))));
  const float ca = 1.0f + a2 * (-0.5f + a2 * (1.0f / 24 + a2 * (-1.0f / 720 + a2 * (1.0f / 40320))));
  const float swap = static_cast<float>(k & 1);
  const float sin_t = sa + swap * (ca - sa), cos_t = ca + swap * (sa - ca);
  *s = sin_t * (1.0f - static_cast<float>(k & 2));
  *c = cos_t * (1.0f - static_cast<float>((k + 1) & 2));
}

/// The fractional turn of a 64-bit fixed-point phase, to 2^-24.
inline float Turns(std::uint64_t phase) { return static_cast<float>(phase >> 40) * 0x1.0p-24f; }

}  // namespace

/// A fraction of a turn per pulse as a 64-bit fixed-point increment.
std::uint64_t TurnIncrement(double turns_per_pulse) {
  const double frac = turns_per_pulse - std::floor(turns_per_pulse);
  const double scaled = std::ldexp(frac, 64);
  if (scaled >= 18446744073709551615.0) return 0;
  return static_cast<std::uint64_t>(scaled);
}

}  // namespace internal

namespace {
constexpr int kChunk = internal::kLidarChunk;
}  // namespace

void Lidar::PatternChunk(std::uint64_t n0, int m, float* sx, float* sy, float* sz, std::uint8_t* lines) const {
  const std::uint64_t L = static_cast<std::uint64_t>(params_.num_lines);
  // The phases at pulse n0, exact (64-bit fixed point), then per pulse in float.
  const float th0 = internal::Turns(n0 * head_increment_);
  const float te0 = internal::Turns(n0 * elevation_increment_);
  const float dh = static_cast<float>(std::ldexp(static_cast<double>(head_increment_), -64));
  const float de = static_cast<float>(std::ldexp(static_cast<double>(elevation_increment_), -64));
  alignas(64) float line_turns[kChunk];
  std::uint64_t l = n0 % L;  // counted up: no division per pulse
  for (int q = 0; q < m; ++q, l = (l + 1 == L ? 0 : l + 1)) {
    lines[q] = static_cast<std::uint8_t>(l);
    line_turns[q] = static_cast<float>(l) / static_cast<float>(L);
  }
  const float amp = static_cast<float>(elevation_amplitude_rad_);
  const float sin_c = static_cast<float>(std::sin(elevation_center_rad_));
  const float cos_c = static_cast<float>(std::cos(elevation_center_rad_));
  for (int q = 0; q < m; ++q) {
    float sa, ca, se_phase, unused;
    internal::SinCosTurns(th0 + static_cast<float>(q) * dh, &sa, &ca);
    internal::SinCosTurns(te0 + static_cast<float>(q) * de + line_turns[q], &se_phase, &unused);
    // elevation = center + delta, |delta| <= amplitude (0.51 rad): sin and cos by Taylor series.
    const float d = amp * se_phase, d2 = d * d;
    const float sd = d * (1.0f - d2 * (1.0f / 6) * (1.0f - d2 * (1.0f / 20) * (1.0f - d2 * (1.0f / 42) * (1.0f - d2 * (1.0f / 72)))));
    const float cd = 1.0f - d2 * 0.5f * (1.0f - d2 * (1.0f / 12) * (1.0f - d2 * (1.0f / 30) * (1.0f - d2 * (1.0f / 56))));
    const float se = sin_c * cd + cos_c * sd, ce = cos_c * cd - sin_c * sd;
    float dx = ce * ca, dy = ce * sa, dz = se;
    // |d| = 1 - O(1e-7): one Newton step of 1/sqrt makes it 1 to float precision.
    const float g = 1.5f - 0.5f * (dx * dx + dy * dy + dz * dz);
    sx[q] = dx * g;
    sy[q] = dy * g;
    sz[q] = dz * g;
  }
}

Eigen::Vector3f Lidar::CalcBeamDirection(std::int64_t pulse, int* line) const {
  // The chunk of its frame that CastChunk computes it in, for the very same bits.
  const std::int64_t N = pulses_per_frame_;
  const std::int64_t i = ((pulse % N) + N) % N;
  const std::int64_t begin = (i / kChunk) * kChunk;
  const int m = static_cast<int>(std::min<std::int64_t>(kChunk, N - begin));
  alignas(64) float sx[kChunk], sy[kChunk], sz[kChunk];
  std::uint8_t lines[kChunk];
  const std::uint64_t n0 = static_cast<std::uint64_t>(pulse - i + begin);
  PatternChunk(n0, m, sx, sy, sz, lines);
  const size_t q = static_cast<size_t>(i - begin);
  if (line != nullptr) *line = lines[q];
  return Eigen::Vector3f(sx[q], sy[q], sz[q]);
}

void Lidar::CalcBeamDirections(std::int64_t first, int count, std::vector<Eigen::Vector3f>* out) const {
  out->resize(static_cast<size_t>(std::max(0, count)));
  const std::int64_t N = pulses_per_frame_;
  alignas(64) float sx[kChunk], sy[kChunk], sz[kChunk];
  std::uint8_t lines[kChunk];
  for (std::int64_t n = first; n < first + count;) {
    const std::int64_t i = ((n % N) + N) % N;
    const std::int64_t begin = (i / kChunk) * kChunk;
    const int m = static_cast<int>(std::min<std::int64_t>(kChunk, N - begin));
    const std::int64_t n0 = n - i + begin;
    PatternChunk(static_cast<std::uint64_t>(n0), m, sx, sy, sz, lines);
    for (std::int64_t k = n; k < std::min(n0 + m, first + count); ++k) {
      const size_t q = static_cast<size_t>(k - n0);
      (*out)[static_cast<size_t>(k - first)] = Eigen::Vector3f(sx[q], sy[q], sz[q]);
    }
    n = n0 + m;
  }
}

}  // namespace spinner::systems
