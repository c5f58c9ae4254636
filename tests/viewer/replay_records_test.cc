// The records against docs/replay.md: the byte offsets written out here (not the encoder's),
// hand-computed bytes, the frames' quantization bound, and the decoders' errors.
#include "spinner/viewer/replay_records.h"

#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

#include "tests/test_utilities/expect_message.h"

namespace spinner::viewer {
namespace {

float F32At(const Bytes& b, std::size_t offset) {
  float v;
  std::memcpy(&v, b.data() + offset, 4);
  return v;
}
double F64At(const Bytes& b, std::size_t offset) {
  double v;
  std::memcpy(&v, b.data() + offset, 8);
  return v;
}
std::uint32_t U32At(const Bytes& b, std::size_t o) {  // little-endian, by hand
  return b[o] | (b[o + 1] << 8) | (b[o + 2] << 16) | (static_cast<std::uint32_t>(b[o + 3]) << 24);
}
int I16At(const Bytes& b, std::size_t o) { return static_cast<std::int16_t>(b[o] | (b[o + 1] << 8)); }
int U16At(const Bytes& b, std::size_t o) { return b[o] | (b[o + 1] << 8); }

TEST(ReplayRecordsTest, APoseIsItsTimeAndTwentySixFloatsAtTheDocumentedOffsets) {
  PoseRecord r;
  r.t = 1.5;
  r.true_p = {1.0f, 2.0f, 3.0f};
  r.true_q = {1.0f, 0.0f, 0.0f, 0.0f};
  r.est_p = {1.25f, 2.25f, 3.25f};
  r.est_q = {0.5f, 0.5f, 0.5f, 0.5f};
  r.ref_p = {-1.0f, -2.0f, -3.0f};
  r.v_W = {0.1f, 0.2f, 0.3f};
  r.omega_B = {0.0f, 0.0f, 9.3f};
  r.rotor_rad_s = {1000.0f, 1001.0f, 1002.0f};
  Bytes b;
  EncodePose(r, &b);
  ASSERT_EQ(b.size(), 112u);  // f64 + 26 f32
  // f64 1.5 = 0x3FF8000000000000, little-endian: six zero bytes, then F8 3F.
  const std::uint8_t t_bytes[8] = {0, 0, 0, 0, 0, 0, 0xF8, 0x3F};
  EXPECT_EQ(std::memcmp(b.data(), t_bytes, 8), 0);
  // f32 1.0 = 0x3F800000: 00 00 80 3F at true_p[0] (offset 8).
  const std::uint8_t one[4] = {0, 0, 0x80, 0x3F};
  EXPECT_EQ(std::memcmp(b.data() + 8, one, 4), 0);
  EXPECT_EQ(F32At(b, 12), 2.0f);
  EXPECT_EQ(F32At(b, 16), 3.0f);
  EXPECT_EQ(F32At(b, 20), 1.0f);   // true_q w
  EXPECT_EQ(F32At(b, 32), 0.0f);   // true_q z
  EXPECT_EQ(F32At(b, 36), 1.25f);  // est_p
  EXPECT_EQ(F32At(b, 44), 3.25f);
  EXPECT_EQ(F32At(b, 48), 0.5f);   // est_q
  EXPECT_EQ(F32At(b, 64), -1.0f);  // ref_p
  EXPECT_EQ(F32At(b, 72), -3.0f);
  EXPECT_EQ(F32At(b, 76), 0.1f);   // true_v
  EXPECT_EQ(F32At(b, 96), 9.3f);   // omega_B z
  EXPECT_EQ(F32At(b, 100), 1000.0f);  // rotor_rad_s
  EXPECT_EQ(F32At(b, 108), 1002.0f);

  const PoseRecord d = DecodePose(b.data(), b.size());
  EXPECT_EQ(d.t, 1.5);
  EXPECT_EQ(d.est_q, r.est_q);
  EXPECT_EQ(d.rotor_rad_s, r.rotor_rad_s);
  EXPECT_EQ(d.omega_B, r.omega_B);
  EXPECT_MESSAGE(DecodePose(b.data(), 104), "poses", "104 bytes", "112");
}

TEST(ReplayRecordsTest, AnUnknownPoseIsNan) {
  Bytes b;
  EncodePose(PoseRecord{}, &b);
  EXPECT_TRUE(std::isnan(F32At(b, 8)));
  EXPECT_TRUE(std::isnan(DecodePose(b.data(), b.size()).est_p.x()));
}

TEST(ReplayRecordsTest, AFrameQuantizesToI16AboutItsOriginWithU16Times) {
  FrameRecord r;
  r.t = 2.1;
  r.t_start = 2.0;
  r.frame_index = 7;
  r.origin = {10.0f, 20.0f, 30.0f};
  // The extent is 32.767 m, so the scale is 32.767 / 32767 = 1 mm: the first raw point's x is
  // the largest code (32767 = FF 7F), its y is the origin's (0), its z -32.767 m (-32767 = 01 80).
  r.raw = {{42.767f, 20.0f, -2.767f}, {10.0f, 20.0f, 30.0f}};
  r.deskewed = {{11.0f, 21.0f, 31.0f}, {9.0f, 19.0f, 29.0f}};
  r.point_t = {2.0, 2.1};
  Bytes b;
  EncodeFrame(r, &b);
  ASSERT_EQ(b.size(), 40u + 14u * 2u);  // no padding for an even n
  EXPECT_EQ(F64At(b, 0), 2.1);
  EXPECT_EQ(F64At(b, 8), 2.0);
  EXPECT_EQ(U32At(b, 16), 2u);  // n
  EXPECT_EQ(U32At(b, 20), 7u);  // frame_index
  EXPECT_EQ(F32At(b, 24), 10.0f);
  EXPECT_EQ(F32At(b, 32), 30.0f);
  const float scale = F32At(b, 36);
  EXPECT_NEAR(scale, 1e-3f, 1e-9f);
  EXPECT_EQ(b[40], 0xFF);
  EXPECT_EQ(b[41], 0x7F);
  EXPECT_EQ(I16At(b, 42), 0);
  EXPECT_EQ(b[44], 0x01);
  EXPECT_EQ(b[45], 0x80);
  EXPECT_EQ(I16At(b, 46), 0);  // the second raw point is the origin
  // deskewed from 40 + 6 n = 52: 1 m = 1000 units.
  EXPECT_EQ(I16At(b, 52), 1000);
  EXPECT_EQ(I16At(b, 56), 1000);
  EXPECT_EQ(I16At(b, 58), -1000);
  // dt from 40 + 12 n = 64: t_start -> 0, t -> 65535.
  EXPECT_EQ(U16At(b, 64), 0);
  EXPECT_EQ(U16At(b, 66), 65535);

  const FrameRecord d = DecodeFrame(b.data(), b.size());
  EXPECT_EQ(d.frame_index, 7u);
  ASSERT_EQ(d.raw.size(), 2u);
  EXPECT_NEAR(d.raw[0].x(), 42.767f, 1e-4f);
  EXPECT_NEAR(d.deskewed[1].z(), 29.0f, 1e-4f);
  EXPECT_DOUBLE_EQ(d.point_t[1], 2.1);
}

TEST(ReplayRecordsTest, FrameQuantizationErrorIsWithinHalfAScaleStep) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-25.0f, 25.0f);
  FrameRecord r;
  r.t = 5.1;
  r.t_start = 5.0;
  r.origin = {3.0f, -4.0f, 1.5f};
  for (int i = 0; i < 500; ++i) {
    r.raw.push_back(r.origin + Eigen::Vector3f(u(rng), u(rng), 0.2f * u(rng)));
    r.deskewed.push_back(r.origin + Eigen::Vector3f(0.5f * u(rng), u(rng), u(rng)));
    r.point_t.push_back(5.0 + 0.1 * i / 499.0);
  }
  Bytes b;
  EncodeFrame(r, &b);
  const FrameRecord d = DecodeFrame(b.data(), b.size());
  ASSERT_GT(d.scale, 0.0f);
  EXPECT_LE(d.scale, 25.0f / 32767.0f * 1.0001f);
  double worst = 0.0;
  for (int i = 0; i < 500; ++i) {
    worst = std::max<double>(worst, (d.raw[i] - r.raw[i]).cwiseAbs().maxCoeff());
    worst = std::max<double>(worst, (d.deskewed[i] - r.deskewed[i]).cwiseAbs().maxCoeff());
    EXPECT_NEAR(d.point_t[i], r.point_t[i], 0.1 / 65535.0);
  }
  // scale / 2, and the float rounding of coordinates near 30 m (2^-19 m).
  EXPECT_LE(worst, d.scale / 2.0 + 4e-6);
  EXPECT_GT(worst, d.scale / 4.0);  // the test's points do fall between the steps
}

TEST(ReplayRecordsTest, AFrameNeedsMatchingEvenCounts) {
  FrameRecord r;
  r.t = 1.0;
  r.raw = {{1, 2, 3}};
  r.deskewed = {{1, 2, 3}};
  r.point_t = {1.0};
  Bytes b;
  EXPECT_MESSAGE(EncodeFrame(r, &b), "frames", "even", "1");
  r.deskewed.clear();
  EXPECT_MESSAGE(EncodeFrame(r, &b), "frames", "deskewed has 0");
}

TEST(ReplayRecordsTest, HorizonMapOccupancyAndPlanRoundTripAtTheirOffsets) {
  Bytes b;
  HorizonRecord h{3.0, 4.5f, 2u, {{1, 2, 3}, {4, 5, 6}}, {{7, 8, 9}, {10, 11, 12}}};
  EncodeHorizon(h, &b);
  ASSERT_EQ(b.size(), 20u + 24u * 2u);
  EXPECT_EQ(F32At(b, 8), 4.5f);
  EXPECT_EQ(U32At(b, 12), 2u);  // status
  EXPECT_EQ(U32At(b, 16), 2u);  // n
  EXPECT_EQ(F32At(b, 20), 1.0f);
  EXPECT_EQ(F32At(b, 20 + 24), 7.0f);  // ref from 20 + 12 n
  const HorizonRecord hd = DecodeHorizon(b.data(), b.size());
  EXPECT_EQ(hd.ref[1], h.ref[1]);
  EXPECT_MESSAGE(DecodeHorizon(b.data(), 40), "horizon", "40 bytes");

  MapRecord m{4.0, 10u, {{1, 2, 3}}};
  EncodeMap(m, &b);
  ASSERT_EQ(b.size(), 28u);
  EXPECT_EQ(U32At(b, 8), 1u);
  EXPECT_EQ(U32At(b, 12), 10u);
  EXPECT_EQ(F32At(b, 24), 3.0f);
  EXPECT_EQ(DecodeMap(b.data(), b.size()).total, 10u);

  OccupancyRecord o{5.0, 0.2f, {{1, 2, 3}}, {{4, 5, 6}, {7, 8, 9}}};
  EncodeOccupancy(o, &b);
  ASSERT_EQ(b.size(), 20u + 36u);
  EXPECT_EQ(F32At(b, 8), 0.2f);
  EXPECT_EQ(U32At(b, 12), 1u);
  EXPECT_EQ(U32At(b, 16), 2u);
  EXPECT_EQ(F32At(b, 32), 4.0f);  // removed from 20 + 12 n_added
  EXPECT_EQ(DecodeOccupancy(b.data(), b.size()).removed[1], o.removed[1]);

  PlanRecord p{6.0, 6.05, 9.0, {{1, 2, 3}, {4, 5, 6}}};
  EncodePlan(p, &b);
  ASSERT_EQ(b.size(), 32u + 24u);
  EXPECT_EQ(F64At(b, 8), 6.05);
  EXPECT_EQ(F64At(b, 16), 9.0);
  EXPECT_EQ(U32At(b, 24), 2u);
  EXPECT_EQ(U32At(b, 28), 0u);
  EXPECT_EQ(F32At(b, 44), 4.0f);
  EXPECT_EQ(DecodePlan(b.data(), b.size()).p[1], p.p[1]);
}

}  // namespace
}  // namespace spinner::viewer
