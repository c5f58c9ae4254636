// The MAVLink 2 codec: CRC, messages, framing, the streaming parser, signing.
#include <gtest/gtest.h>

#include <cstring>
#include <deque>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "spinner/systems/hardware/byte_transport.h"
#include "spinner/systems/hardware/mavlink_crc.h"
#include "spinner/systems/hardware/mavlink_frame.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/mavlink_messages.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/hex.h"

namespace spinner::systems::hardware {
namespace {

using ::spinner::testing::FromHex;

using Bytes = std::vector<std::uint8_t>;

// An independent, bit-wise CRC-16/MCRF4XX (reflected 0x1021 = 0x8408, init 0xFFFF).
std::uint16_t ReferenceCrc(const std::uint8_t* data, std::size_t size, std::uint16_t crc = 0xFFFF) {
  for (std::size_t i = 0; i < size; ++i) {
    crc = static_cast<std::uint16_t>(crc ^ data[i]);
    for (int b = 0; b < 8; ++b) {
      crc = static_cast<std::uint16_t>((crc & 1) ? (crc >> 1) ^ 0x8408 : crc >> 1);
    }
  }
  return crc;
}

template <typename M>
Bytes EncodeOne(MavlinkEncoder* encoder, const M& message) {
  Bytes out(kMavlinkMaxFrameLength);
  out.resize(encoder->Encode(message, out.data()));
  return out;
}

std::vector<MavlinkFrame> FeedAll(MavlinkParser* parser, const Bytes& bytes) {
  std::vector<MavlinkFrame> frames;
  parser->Feed(bytes.data(), bytes.size(), [&](const MavlinkFrame& f) { frames.push_back(f); });
  return frames;
}

void Append(Bytes* stream, const Bytes& more) { stream->insert(stream->end(), more.begin(), more.end()); }

// A frame with a checksum made with the given CRC_EXTRA, for ids the codec does not know.
Bytes HandFrame(std::uint32_t id, std::uint8_t crc_extra, const Bytes& payload, std::uint8_t seq = 0) {
  Bytes f;
  f.reserve(kMavlinkMaxFrameLength);  // (also keeps GCC 12's -Warray-bounds quiet)
  for (std::uint8_t b : {kMavlinkStx, static_cast<std::uint8_t>(payload.size()), std::uint8_t{0},
                         std::uint8_t{0}, seq, std::uint8_t{1}, std::uint8_t{1},
                         static_cast<std::uint8_t>(id), static_cast<std::uint8_t>(id >> 8),
                         static_cast<std::uint8_t>(id >> 16)}) {
    f.push_back(b);
  }
  Append(&f, payload);
  std::uint16_t crc = ReferenceCrc(f.data() + 1, f.size() - 1);
  crc = ReferenceCrc(&crc_extra, 1, crc);
  f.push_back(static_cast<std::uint8_t>(crc & 0xFF));
  f.push_back(static_cast<std::uint8_t>(crc >> 8));
  return f;
}

// The frames of a varied valid stream (unsigned), each message at least once.
std::vector<Bytes> SampleFrames(MavlinkEncoder* encoder, std::mt19937* rng, int count) {
  std::vector<Bytes> frames;
  std::uniform_real_distribution<float> u(-10.0f, 10.0f);
  for (int i = 0; i < count; ++i) {
    switch (i % 6) {
      case 0: { Heartbeat m; m.type = 2; m.custom_mode = (*rng)(); frames.push_back(EncodeOne(encoder, m)); break; }
      case 1: { Attitude m; m.roll = u(*rng); m.time_boot_ms = (*rng)(); frames.push_back(EncodeOne(encoder, m)); break; }
      case 2: { HighresImu m; m.xacc = u(*rng); m.zgyro = u(*rng); m.id = 1; frames.push_back(EncodeOne(encoder, m)); break; }
      case 3: { SetActuatorControlTarget m; m.controls[0] = u(*rng); m.controls[2] = u(*rng); frames.push_back(EncodeOne(encoder, m)); break; }
      case 4: { EscStatus m; m.rpm = {1000, 2000, -3000, 0}; m.voltage[1] = u(*rng); frames.push_back(EncodeOne(encoder, m)); break; }
      default: { Odometry m; m.x = u(*rng); m.q = {1, 0, 0, 0}; m.quality = -1; frames.push_back(EncodeOne(encoder, m)); break; }
    }
  }
  return frames;
}

std::uint64_t Rejections(const MavlinkParserStats& s) {
  return s.skipped_bytes + s.bad_crc + s.truncated + s.unknown_message_id + s.bad_length +
         s.bad_incompat_flags + s.unsigned_rejected + s.bad_signature + s.stale_timestamp +
         s.replayed + s.signing_streams_full;
}

TEST(MavlinkCrcTest, CheckValue) {
  const std::string check = "123456789";
  const auto* data = reinterpret_cast<const std::uint8_t*>(check.data());
  EXPECT_EQ(MavlinkCrc(data, check.size()), 0x6F91);
  EXPECT_EQ(ReferenceCrc(data, check.size()), 0x6F91);
  std::uint16_t crc = kMavlinkCrcInit;
  for (char c : check) crc = MavlinkCrcAccumulate(static_cast<std::uint8_t>(c), crc);
  EXPECT_EQ(crc, 0x6F91);
}

TEST(MavlinkMessagesTest, TableMatchesStructs) {
  EXPECT_EQ(FindMavlinkMessageInfo(331)->crc_extra, 91);
  EXPECT_EQ(FindMavlinkMessageInfo(105)->max_length, 63);
  EXPECT_EQ(FindMavlinkMessageInfo(291)->crc_extra, 10);
  EXPECT_EQ(FindMavlinkMessageInfo(139)->crc_extra, 168);
  EXPECT_EQ(FindMavlinkMessageInfo(0)->crc_extra, 50);
  EXPECT_EQ(FindMavlinkMessageInfo(30)->crc_extra, 39);
  EXPECT_EQ(FindMavlinkMessageInfo(93), nullptr);
}

// A fixed test vector: ATTITUDE (1234, .1, -.2, .3, 1, 2, 3) from sysid 1, compid 1, seq 1
// (node-mavlink writes the same bytes: node_mavlink_peer_test.cc).
TEST(MavlinkFrameTest, AttitudeTestVector) {
  const Bytes expected = FromHex(
      "fd1c00000101011e0000d2040000cdcccc3dcdcc4cbe9a99993e0000803f0000004000004040633a");
  Attitude a;
  a.time_boot_ms = 1234;
  a.roll = 0.1f; a.pitch = -0.2f; a.yaw = 0.3f;
  a.rollspeed = 1; a.pitchspeed = 2; a.yawspeed = 3;
  MavlinkEncoder encoder(1, 1);
  encoder.set_sequence(1);
  EXPECT_EQ(EncodeOne(&encoder, a), expected);
  EXPECT_EQ(encoder.sequence(), 2);

  MavlinkParser parser;
  const auto frames = FeedAll(&parser, expected);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].sequence, 1);
  EXPECT_EQ(frames[0].system_id, 1);
  EXPECT_EQ(frames[0].component_id, 1);
  EXPECT_EQ(frames[0].message_id, 30u);
  EXPECT_EQ(frames[0].checksum, 0x3a63);
  Attitude d;
  ASSERT_TRUE(Decode(frames[0], &d));
  EXPECT_EQ(d.time_boot_ms, 1234u);
  EXPECT_EQ(d.roll, 0.1f);
  EXPECT_EQ(d.pitch, -0.2f);
  EXPECT_EQ(d.yaw, 0.3f);
  EXPECT_EQ(d.rollspeed, 1.0f);
  EXPECT_EQ(d.pitchspeed, 2.0f);
  EXPECT_EQ(d.yawspeed, 3.0f);
  Heartbeat h;
  EXPECT_FALSE(Decode(frames[0], &h));
}

TEST(MavlinkMessagesTest, FieldOffsets) {
  HighresImu imu;
  imu.time_usec = 0x0102030405060708ULL;
  imu.temperature = 1.0f;
  imu.fields_updated = 0xABCD;
  imu.id = 7;
  std::uint8_t p[HighresImu::kMaxLength] = {};
  PackPayload(imu, p);
  EXPECT_EQ(p[0], 0x08);
  EXPECT_EQ(p[7], 0x01);
  EXPECT_EQ(p[59], 0x3f);  // 1.0f = 0x3f800000 at 56
  EXPECT_EQ(p[60], 0xCD);
  EXPECT_EQ(p[61], 0xAB);
  EXPECT_EQ(p[62], 7);

  EscStatus esc;
  esc.rpm = {-1, 0, 0, 0x11223344};
  esc.current[3] = 2.0f;  // 0x40000000 at 52
  esc.index = 4;
  std::uint8_t e[EscStatus::kMaxLength] = {};
  PackPayload(esc, e);
  EXPECT_EQ(e[8], 0xFF);
  EXPECT_EQ(e[11], 0xFF);
  EXPECT_EQ(e[20], 0x44);
  EXPECT_EQ(e[55], 0x40);
  EXPECT_EQ(e[56], 4);

  Odometry o;
  o.q = {0, 0, 0, 2.0f};  // q[3] at 32
  o.velocity_covariance[20] = 2.0f;  // at 144 + 80 = 224
  o.frame_id = 1; o.child_frame_id = 2; o.reset_counter = 3; o.estimator_type = 4; o.quality = -1;
  std::uint8_t q[Odometry::kMaxLength] = {};
  PackPayload(o, q);
  EXPECT_EQ(q[35], 0x40);
  EXPECT_EQ(q[227], 0x40);
  EXPECT_EQ(q[228], 1);
  EXPECT_EQ(q[229], 2);
  EXPECT_EQ(q[230], 3);
  EXPECT_EQ(q[231], 4);
  EXPECT_EQ(q[232], 0xFF);

  SetActuatorControlTarget s;
  s.controls[7] = 2.0f;  // at 36
  s.group_mlx = 1; s.target_system = 2; s.target_component = 3;
  std::uint8_t c[SetActuatorControlTarget::kMaxLength] = {};
  PackPayload(s, c);
  EXPECT_EQ(c[39], 0x40);
  EXPECT_EQ(c[40], 1);
  EXPECT_EQ(c[41], 2);
  EXPECT_EQ(c[42], 3);

  Heartbeat hb;
  hb.custom_mode = 0x01020304; hb.type = 5; hb.autopilot = 6; hb.base_mode = 7; hb.system_status = 8;
  std::uint8_t b[Heartbeat::kMaxLength] = {};
  PackPayload(hb, b);
  EXPECT_EQ(Bytes(b, b + 9), (Bytes{4, 3, 2, 1, 5, 6, 7, 8, 3}));
}

// Random payload bytes -> struct -> frame -> parser -> struct -> payload bytes: identical.
template <typename M>
void RoundTrip(std::mt19937* rng, MavlinkEncoder* encoder, MavlinkParser* parser) {
  for (int trial = 0; trial < 200; ++trial) {
    std::uint8_t original[M::kMaxLength];
    for (auto& b : original) b = static_cast<std::uint8_t>((*rng)());
    if (trial % 4 == 0) {  // trailing zeros, to be trimmed
      std::fill(original + (*rng)() % M::kMaxLength, original + M::kMaxLength, 0);
    }
    M message;
    UnpackPayload(original, &message);
    const auto frames = FeedAll(parser, EncodeOne(encoder, message));
    ASSERT_EQ(frames.size(), 1u) << M::kMessageId;
    M decoded;
    ASSERT_TRUE(Decode(frames[0], &decoded));
    std::uint8_t repacked[M::kMaxLength];
    PackPayload(decoded, repacked);
    ASSERT_EQ(0, std::memcmp(original, repacked, M::kMaxLength)) << M::kMessageId << " trial " << trial;
  }
}

TEST(MavlinkFrameTest, EveryMessageRoundTrips) {
  std::mt19937 rng(8);
  MavlinkEncoder encoder(42, 200);
  MavlinkParser parser;
  RoundTrip<Heartbeat>(&rng, &encoder, &parser);
  RoundTrip<Attitude>(&rng, &encoder, &parser);
  RoundTrip<HighresImu>(&rng, &encoder, &parser);
  RoundTrip<SetActuatorControlTarget>(&rng, &encoder, &parser);
  RoundTrip<EscStatus>(&rng, &encoder, &parser);
  RoundTrip<Odometry>(&rng, &encoder, &parser);
  EXPECT_EQ(parser.stats().frames, 1200u);
  EXPECT_EQ(Rejections(parser.stats()), 0u);
  EXPECT_EQ(parser.stats().lost, 0u);

  // Field for field, for the messages the flight stack uses.
  HighresImu imu;
  imu.time_usec = 123456789012345ULL; imu.xacc = 0.5f; imu.zacc = -9.81f; imu.xgyro = 0.01f;
  imu.zgyro = 58.4f; imu.temperature = 31.5f; imu.fields_updated = 0x1FFF; imu.id = 2;
  HighresImu imu_back;
  ASSERT_TRUE(Decode(FeedAll(&parser, EncodeOne(&encoder, imu)).at(0), &imu_back));
  EXPECT_EQ(imu_back.time_usec, imu.time_usec);
  EXPECT_EQ(imu_back.zacc, imu.zacc);
  EXPECT_EQ(imu_back.zgyro, imu.zgyro);
  EXPECT_EQ(imu_back.fields_updated, imu.fields_updated);
  EXPECT_EQ(imu_back.id, 2);
  EscStatus esc;
  esc.rpm = {12000, -11000, 13000, 0}; esc.voltage = {15.1f, 15.0f, 14.9f, 0}; esc.index = 0;
  EscStatus esc_back;
  ASSERT_TRUE(Decode(FeedAll(&parser, EncodeOne(&encoder, esc)).at(0), &esc_back));
  EXPECT_EQ(esc_back.rpm, esc.rpm);
  EXPECT_EQ(esc_back.voltage, esc.voltage);
}

TEST(MavlinkFrameTest, TrailingZerosTrimmedAndZeroFilled) {
  MavlinkEncoder encoder(1, 1);
  Heartbeat zero;
  zero.mavlink_version = 0;
  const Bytes f = EncodeOne(&encoder, zero);
  EXPECT_EQ(f[1], 1);  // all zero: the first byte stays
  EXPECT_EQ(f.size(), 12u + 1u);

  HighresImu imu;  // only time_usec set: trimmed to its last nonzero byte
  imu.time_usec = 0x0500;
  const Bytes g = EncodeOne(&encoder, imu);
  EXPECT_EQ(g[1], 2);
  HighresImu back;
  back.xacc = 1;
  back.id = 9;
  MavlinkParser parser;
  ASSERT_TRUE(Decode(FeedAll(&parser, g).at(0), &back));
  EXPECT_EQ(back.time_usec, 0x0500u);
  EXPECT_EQ(back.xacc, 0.0f);
  EXPECT_EQ(back.id, 0);

  // node-mavlink sends an all-zero payload with len 0.
  const Bytes empty = HandFrame(Heartbeat::kMessageId, Heartbeat::kCrcExtra, {});
  const auto frames = FeedAll(&parser, empty);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].payload_length, 0);
  Heartbeat h;
  h.type = 7;
  h.mavlink_version = 3;
  ASSERT_TRUE(Decode(frames[0], &h));
  EXPECT_EQ(h.type, 0);
  EXPECT_EQ(h.custom_mode, 0u);
  EXPECT_EQ(h.mavlink_version, 0);

  // A MAVLink-1-length HIGHRES_IMU (no extension) decodes with id 0.
  Bytes payload(62, 0x11);
  const auto v1 = FeedAll(&parser, HandFrame(HighresImu::kMessageId, HighresImu::kCrcExtra, payload));
  ASSERT_TRUE(Decode(v1.at(0), &back));
  EXPECT_EQ(back.id, 0);
  EXPECT_EQ(back.fields_updated, 0x1111);
}

TEST(MavlinkParserTest, ArbitraryChunks) {
  std::mt19937 rng(3);
  MavlinkEncoder encoder(1, 1);
  Bytes stream;
  const auto frames = SampleFrames(&encoder, &rng, 60);
  for (const Bytes& f : frames) Append(&stream, f);
  for (int mode = 0; mode < 3; ++mode) {
    MavlinkParser parser;
    std::vector<MavlinkFrame> got;
    std::size_t at = 0;
    while (at < stream.size()) {
      std::size_t n = mode == 0 ? 1 : mode == 1 ? 1 + rng() % 7 : 1 + rng() % 300;
      n = std::min(n, stream.size() - at);
      parser.Feed(stream.data() + at, n, [&](const MavlinkFrame& f) { got.push_back(f); });
      at += n;
    }
    ASSERT_EQ(got.size(), frames.size()) << "mode " << mode;
    for (std::size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].sequence, static_cast<std::uint8_t>(i));
      EXPECT_EQ(got[i].payload_length, frames[i][1]);
      EXPECT_EQ(0, std::memcmp(got[i].payload.data(), frames[i].data() + 10, frames[i][1]));
    }
    EXPECT_EQ(Rejections(parser.stats()), 0u);
  }
}

TEST(MavlinkParserTest, GarbageBetweenFrames) {
  std::mt19937 rng(4);
  MavlinkEncoder encoder(1, 1);
  const auto frames = SampleFrames(&encoder, &rng, 120);
  Bytes stream;
  for (const Bytes& f : frames) {
    const int garbage = static_cast<int>(rng() % 40);
    for (int i = 0; i < garbage; ++i) {
      // Plenty of start bytes among the garbage.
      stream.push_back(rng() % 4 == 0 ? kMavlinkStx : static_cast<std::uint8_t>(rng()));
    }
    Append(&stream, f);
  }
  Append(&stream, Bytes(300, 0x00));  // flush any garbage candidate still waiting for bytes
  MavlinkParser parser;
  const auto got = FeedAll(&parser, stream);
  ASSERT_EQ(got.size(), frames.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i].sequence, static_cast<std::uint8_t>(i));
  EXPECT_GT(parser.stats().skipped_bytes, 0u);
  EXPECT_EQ(parser.stats().lost, 0u);
  // Every byte is accounted for: in a delivered frame, discarded, or waiting in the buffer.
  std::size_t frame_bytes = 0;
  for (const Bytes& f : frames) frame_bytes += f.size();
  EXPECT_EQ(frame_bytes + parser.stats().discarded_bytes + parser.buffered(), stream.size());
  EXPECT_GT(parser.stats().discarded_bytes, parser.stats().skipped_bytes)
      << "the start bytes of rejected candidates are discarded too";
  const std::size_t buffered = parser.buffered();
  const std::uint64_t discarded = parser.stats().discarded_bytes;
  parser.Reset();
  EXPECT_EQ(parser.buffered(), 0u);
  EXPECT_EQ(parser.stats().discarded_bytes, discarded + buffered);
}

TEST(MavlinkParserTest, SingleBitFlipsRejectedAndCounted) {
  std::mt19937 rng(5);
  MavlinkEncoder encoder(1, 1);
  const auto frames = SampleFrames(&encoder, &rng, 12);
  for (std::size_t which = 0; which < 6; ++which) {
    const Bytes& victim = frames[which + 1];
    for (std::size_t bit = 0; bit < victim.size() * 8; ++bit) {
      Bytes stream = frames[which];
      Bytes flipped = victim;
      flipped[bit / 8] = static_cast<std::uint8_t>(flipped[bit / 8] ^ (1u << (bit % 8)));
      Append(&stream, flipped);
      for (std::size_t k = which + 2; k < frames.size(); ++k) Append(&stream, frames[k]);
      Append(&stream, Bytes(280, 0));
      MavlinkParser parser;
      const auto got = FeedAll(&parser, stream);
      ASSERT_EQ(got.size(), frames.size() - which - 1) << "message " << which << " bit " << bit;
      EXPECT_EQ(got[0].sequence, frames[which][4]);
      for (std::size_t k = 1; k < got.size(); ++k) EXPECT_EQ(got[k].sequence, frames[which + 1 + k][4]);
      EXPECT_GT(Rejections(parser.stats()), 0u);
    }
  }
}

TEST(MavlinkParserTest, TruncatedWrongCrcUnknownIdOversize) {
  MavlinkEncoder encoder(1, 1);
  Odometry odo;
  odo.x = 1;
  odo.pose_covariance.fill(0.5f);
  const Bytes odometry = EncodeOne(&encoder, odo);
  Heartbeat hb;
  const Bytes heartbeat = EncodeOne(&encoder, hb);

  {  // a frame cut off, then valid frames
    MavlinkParser parser;
    Bytes stream(odometry.begin(), odometry.begin() + 60);
    for (int i = 0; i < 15; ++i) Append(&stream, EncodeOne(&encoder, hb));
    const auto got = FeedAll(&parser, stream);
    EXPECT_EQ(got.size(), 15u);
    EXPECT_EQ(parser.stats().truncated, 1u);
    EXPECT_EQ(parser.stats().bad_crc, 0u);
  }
  {  // wrong checksum
    MavlinkParser parser;
    ASSERT_EQ(heartbeat.size(), 21u);  // len 9
    Bytes bad = heartbeat;
    bad[20] ^= 0x55;
    Bytes stream = bad;
    Append(&stream, heartbeat);
    const auto got = FeedAll(&parser, stream);
    EXPECT_EQ(got.size(), 1u);
    EXPECT_EQ(parser.stats().bad_crc, 1u);
    EXPECT_EQ(parser.stats().truncated, 0u);
  }
  {  // unknown message id (its payload full of start bytes is not counted again)
    MavlinkParser parser;
    Bytes stream = HandFrame(9999, 17, Bytes(40, kMavlinkStx));
    Append(&stream, heartbeat);
    const auto got = FeedAll(&parser, stream);
    EXPECT_EQ(got.size(), 1u);
    EXPECT_EQ(parser.stats().unknown_message_id, 1u);
    EXPECT_EQ(parser.stats().bad_crc, 0u);
    // ... unless the parser is told its CRC_EXTRA.
    parser.AddMessage(MavlinkMessageInfo{9999, "TEST", 17, 0, 40});
    EXPECT_EQ(FeedAll(&parser, HandFrame(9999, 17, Bytes(40, kMavlinkStx))).size(), 1u);
  }
  {  // oversized len for the message
    MavlinkParser parser;
    Bytes stream = HandFrame(Heartbeat::kMessageId, Heartbeat::kCrcExtra, Bytes(20, 1));
    Append(&stream, heartbeat);
    const auto got = FeedAll(&parser, stream);
    EXPECT_EQ(got.size(), 1u);
    EXPECT_EQ(parser.stats().bad_length, 1u);
  }
  {  // an unknown incompatibility flag
    MavlinkParser parser;
    Bytes odd = heartbeat;
    odd[2] = 0x02;
    Bytes stream = odd;
    Append(&stream, heartbeat);
    EXPECT_EQ(FeedAll(&parser, stream).size(), 1u);
    EXPECT_EQ(parser.stats().bad_incompat_flags, 1u);
  }
}

TEST(MavlinkParserTest, SequenceLossAcrossWrap) {
  MavlinkEncoder a(1, 1), b(2, 1);
  a.set_sequence(250);
  MavlinkParser parser;
  Heartbeat hb;
  hb.type = 1;
  for (int i = 0; i < 12; ++i) {  // sequences 250..255, 0..5
    const Bytes f = EncodeOne(&a, hb);
    if (f[4] == 252 || f[4] == 254 || f[4] == 255 || f[4] == 1) continue;  // lost: 4
    FeedAll(&parser, f);
    FeedAll(&parser, EncodeOne(&b, hb));  // an interleaved sender without loss
  }
  EXPECT_EQ(parser.sequence_stats(1, 1).received, 8u);
  EXPECT_EQ(parser.sequence_stats(1, 1).lost, 4u);
  EXPECT_EQ(parser.sequence_stats(1, 1).last_sequence, 5);
  EXPECT_EQ(parser.sequence_stats(2, 1).lost, 0u);
  EXPECT_EQ(parser.sequence_stats(2, 1).received, 8u);
  EXPECT_EQ(parser.sequence_stats(3, 3).received, 0u);
  EXPECT_EQ(parser.stats().lost, 4u);
}

MavlinkSecretKey Key(std::uint8_t seed) {
  MavlinkSecretKey key;
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(seed * 31 + i);
  return key;
}

TEST(MavlinkSigningTest, SignedFramesVerifyAndBadOnesAreRejected) {
  MavlinkEncoder encoder(1, 1);
  encoder.EnableSigning(Key(1), 7, /*use_wall_clock=*/false);
  encoder.set_signing_timestamp(1000);
  SetActuatorControlTarget cmd;
  cmd.controls = {0.5f, 0.6f, 0.7f, 0, 0, 0, 0, 0};
  const Bytes signed1 = EncodeOne(&encoder, cmd);
  EXPECT_EQ(signed1[2], kMavlinkIncompatSigned);
  EXPECT_EQ(signed1.size(), 12u + 20u + 13u);  // trimmed after controls[2]
  EXPECT_EQ(signed1[signed1.size() - 13], 7);
  EXPECT_EQ(encoder.signing_timestamp(), 1001u);

  MavlinkParser parser;
  parser.RequireSigning(Key(1), /*use_wall_clock=*/false);
  auto got = FeedAll(&parser, signed1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].is_signed);
  EXPECT_TRUE(got[0].signature_verified);
  EXPECT_EQ(got[0].link_id, 7);
  EXPECT_EQ(got[0].signing_timestamp, 1001u);
  SetActuatorControlTarget back;
  ASSERT_TRUE(Decode(got[0], &back));
  EXPECT_EQ(back.controls, cmd.controls);

  // Replayed: the same frame again.
  EXPECT_TRUE(FeedAll(&parser, signed1).empty());
  EXPECT_EQ(parser.stats().replayed, 1u);

  // Unsigned.
  MavlinkEncoder plain(1, 1);
  EXPECT_TRUE(FeedAll(&parser, EncodeOne(&plain, cmd)).empty());
  EXPECT_EQ(parser.stats().unsigned_rejected, 1u);

  // A wrong key.
  MavlinkEncoder intruder(1, 1);
  intruder.EnableSigning(Key(2), 7, false);
  intruder.set_signing_timestamp(5000);
  EXPECT_TRUE(FeedAll(&parser, EncodeOne(&intruder, cmd)).empty());
  EXPECT_EQ(parser.stats().bad_signature, 1u);

  // A tampered payload with a recomputed checksum (the signature no longer matches).
  Bytes tampered = EncodeOne(&encoder, cmd);
  tampered[10] ^= 0x01;
  const std::size_t len = tampered[1];
  std::uint16_t crc = ReferenceCrc(tampered.data() + 1, 9 + len);
  const std::uint8_t extra = SetActuatorControlTarget::kCrcExtra;
  crc = ReferenceCrc(&extra, 1, crc);
  tampered[10 + len] = static_cast<std::uint8_t>(crc & 0xFF);
  tampered[11 + len] = static_cast<std::uint8_t>(crc >> 8);
  EXPECT_TRUE(FeedAll(&parser, tampered).empty());
  EXPECT_EQ(parser.stats().bad_signature, 2u);

  // The next genuine frame (newer timestamp) is accepted; the counts are separate.
  EXPECT_EQ(FeedAll(&parser, EncodeOne(&encoder, cmd)).size(), 1u);
  EXPECT_EQ(parser.stats().frames, 2u);
  EXPECT_EQ(parser.stats().bad_crc, 0u);

  // The timestamp is kept per (link_id, sysid, compid): another link starts afresh.
  MavlinkEncoder other_link(1, 1);
  other_link.EnableSigning(Key(1), 8, false);
  EXPECT_EQ(FeedAll(&parser, EncodeOne(&other_link, cmd)).size(), 1u);

  // A parser without a key delivers signed frames unverified.
  MavlinkParser open;
  got = FeedAll(&open, signed1);
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].is_signed);
  EXPECT_FALSE(got[0].signature_verified);

  // Wall-clock timestamps are since 2015 in 10 us units (>= 2024-01-01 here).
  EXPECT_GT(MavlinkSigningTimestampNow(), 283996800ULL * 100000ULL);
}

// Past kMavlinkMaxSenders senders, frames are still delivered but their sequence numbers are
// not tracked; the tables were allocated with the parser, so a flood of ids allocates nothing.
TEST(MavlinkParserTest, SendersPastTheTableAreDeliveredUntracked) {
  Bytes stream;
  constexpr int kSenders = 100;
  for (int round = 0; round < 3; ++round) {
    for (int id = 1; id <= kSenders; ++id) {
      MavlinkEncoder encoder(static_cast<std::uint8_t>(id), 1);
      encoder.set_sequence(static_cast<std::uint8_t>(2 * round));  // one lost between rounds
      Heartbeat hb;
      hb.custom_mode = static_cast<std::uint32_t>(id);
      Append(&stream, EncodeOne(&encoder, hb));
    }
  }
  MavlinkParser parser;
  std::size_t delivered = 0;
  long allocations = 0;
  {
    spinner::testing::CountAllocations count;
    parser.Feed(stream.data(), stream.size(), [&](const MavlinkFrame&) { ++delivered; });
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(delivered, 3u * kSenders);
  const std::size_t tracked = kMavlinkMaxSenders;
  EXPECT_EQ(parser.stats().untracked_frames, 3u * (kSenders - tracked));
  EXPECT_EQ(parser.stats().lost, 2u * tracked);
  EXPECT_EQ(parser.sequence_stats(static_cast<std::uint8_t>(tracked), 1).received, 3u);
  EXPECT_EQ(parser.sequence_stats(static_cast<std::uint8_t>(tracked), 1).lost, 2u);
  EXPECT_EQ(parser.sequence_stats(static_cast<std::uint8_t>(tracked + 1), 1).received, 0u);
}

// A known answer computed outside this code, with python3's hashlib and a bit-wise CRC:
//   key = hashlib.sha256(b"spinner-test-key").digest()
//   frame = fd 09 01 00 00 2a bf 00 00 00 (len 9, signed, seq 0, sysid 42, compid 191, id 0)
//           | struct.pack('<IBBBBB', 0xDEADBEEF, 2, 12, 129, 4, 3)
//           | CRC-16/MCRF4XX(frame[1:] + [50]) LE
//   signed = frame | link_id 03 | timestamp 0x0123456789AB (6 bytes LE)
//            | hashlib.sha256(key + frame + link_id + timestamp).digest()[:6]
TEST(MavlinkSigningTest, KnownAnswerFromPythonHashlib) {
  const Bytes key_bytes = FromHex("7c0dda4973c974b036574790642181210fa1e703ca8ade42cccfaa4638ed0127");
  const std::string expected =
      "fd090100002abf000000efbeadde020c8104039ef403ab89674523014a5721321ae9";
  MavlinkSecretKey key{};
  std::copy(key_bytes.begin(), key_bytes.end(), key.begin());

  MavlinkEncoder encoder(42, 191);
  encoder.EnableSigning(key, 3, /*use_wall_clock=*/false);
  encoder.set_signing_timestamp(0x0123456789AB - 1);
  Heartbeat hb;
  hb.custom_mode = 0xDEADBEEF;
  hb.type = 2;
  hb.autopilot = 12;
  hb.base_mode = 129;
  hb.system_status = 4;
  hb.mavlink_version = 3;
  const Bytes ours = EncodeOne(&encoder, hb);
  EXPECT_EQ(ours, FromHex(expected));

  MavlinkParser parser;
  parser.RequireSigning(key, false);
  const auto got = FeedAll(&parser, FromHex(expected));
  ASSERT_EQ(got.size(), 1u);
  EXPECT_TRUE(got[0].signature_verified);
  EXPECT_EQ(got[0].link_id, 3);
  EXPECT_EQ(got[0].signing_timestamp, 0x0123456789ABu);

  // Every flipped bit is rejected and counted; one in the signature as a bad signature.
  const Bytes vector = FromHex(expected);
  for (std::size_t bit = 0; bit < vector.size() * 8; ++bit) {
    Bytes flipped = vector;
    flipped[bit / 8] = static_cast<std::uint8_t>(flipped[bit / 8] ^ (1u << (bit % 8)));
    MavlinkParser fresh;
    fresh.RequireSigning(key, false);
    EXPECT_TRUE(FeedAll(&fresh, flipped).empty()) << "bit " << bit;
    EXPECT_GT(Rejections(fresh.stats()), 0u) << "bit " << bit;
    if (bit >= (vector.size() - 13) * 8) {
      EXPECT_EQ(fresh.stats().bad_signature, 1u) << "bit " << bit << " (link id, timestamp, signature)";
    }
  }
}

// One signed HEARTBEAT from (sysid 1, compid 1) on `link_id` with the given timestamp.
Bytes SignedAt(const MavlinkSecretKey& key, std::uint8_t link_id, std::uint64_t timestamp,
               std::uint8_t system_id = 1) {
  MavlinkEncoder encoder(system_id, 1);
  encoder.EnableSigning(key, link_id, /*use_wall_clock=*/false);
  encoder.set_signing_timestamp(timestamp - 1);
  Heartbeat hb;
  hb.type = 2;
  Bytes frame = EncodeOne(&encoder, hb);
  EXPECT_EQ(encoder.signing_timestamp(), timestamp);
  return frame;
}

// A new stream is accepted only if its timestamp is at most one minute behind the local
// timestamp; ahead is fine and moves the local timestamp.
TEST(MavlinkSigningTest, NewStreamWithinOneMinuteOfLocalTimestamp) {
  const MavlinkSecretKey key = Key(5);
  const std::uint64_t now = 500000000;  // local timestamp (10 us units)
  MavlinkParser parser;
  parser.RequireSigning(key, /*use_wall_clock=*/false);
  parser.set_signing_timestamp(now);

  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 0, now - kMavlinkSigningWindow)).size(), 1u)
      << "exactly one minute behind";
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 1, now - kMavlinkSigningWindow - 1)).size(), 0u)
      << "one minute and 10 us behind";
  EXPECT_EQ(parser.stats().stale_timestamp, 1u);
  EXPECT_EQ(parser.stats().replayed, 0u);
  EXPECT_EQ(parser.signing_timestamp(), now) << "a frame behind does not move the local time";

  // The rejected frame did not open its stream: a fresh timestamp on link 1 starts it.
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 1, now - 10)).size(), 1u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 1, now - 20)).size(), 0u);
  EXPECT_EQ(parser.stats().replayed, 1u) << "behind its own stream's last: replayed";

  // A stream far ahead is accepted, and the local timestamp follows it.
  const std::uint64_t ahead = now + 100 * kMavlinkSigningWindow;
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 2, ahead)).size(), 1u);
  EXPECT_EQ(parser.signing_timestamp(), ahead);
  // Now a new stream at the old local time is stale; the known streams still go on.
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 3, now)).size(), 0u);
  EXPECT_EQ(parser.stats().stale_timestamp, 2u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 0, now + 1)).size(), 1u)
      << "a known stream is checked against its own last timestamp only";
  EXPECT_EQ(parser.stats().frames, 4u);

  // Streams are (link_id, sysid, compid): another sysid on link 0 is a new stream.
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 0, now + 2, /*system_id=*/2)).size(), 0u);
  EXPECT_EQ(parser.stats().stale_timestamp, 3u);
}

TEST(MavlinkSigningTest, TimestampMustIncreaseOnAStream) {
  const MavlinkSecretKey key = Key(6);
  MavlinkParser parser;
  parser.RequireSigning(key, /*use_wall_clock=*/false);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 1000)).size(), 1u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 1000)).size(), 0u) << "equal";
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 999)).size(), 0u) << "older";
  EXPECT_EQ(parser.stats().replayed, 2u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 1001)).size(), 1u) << "newer by 10 us";
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 0xFFFFFFFFFFFFULL)).size(), 1u) << "the largest";
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 4, 0xFFFFFFFFFFFEULL)).size(), 0u);
  EXPECT_EQ(parser.stats().replayed, 3u);
  EXPECT_EQ(parser.stats().stale_timestamp, 0u);
  EXPECT_EQ(parser.stats().bad_signature, 0u);
  EXPECT_EQ(parser.stats().frames, 3u);
  EXPECT_EQ(parser.signing_timestamp(), 0xFFFFFFFFFFFFULL);
}

// The stream table holds kMavlinkMaxSigningStreams streams; a new one past that is rejected
// and counted, while the known streams go on.
TEST(MavlinkSigningTest, SigningStreamTableFull) {
  const MavlinkSecretKey key = Key(9);
  MavlinkParser parser;
  parser.RequireSigning(key, /*use_wall_clock=*/false);
  for (std::size_t link = 0; link < kMavlinkMaxSigningStreams; ++link) {
    ASSERT_EQ(FeedAll(&parser, SignedAt(key, static_cast<std::uint8_t>(link), 1000 + link)).size(), 1u);
  }
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 200, 5000)).size(), 0u);
  EXPECT_EQ(parser.stats().signing_streams_full, 1u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 0, 6000)).size(), 1u) << "a known stream";
  EXPECT_EQ(parser.stats().frames, kMavlinkMaxSigningStreams + 1);
}

// With the wall clock, the window is measured from MavlinkSigningTimestampNow() (the margins,
// 30 s either side of the one-minute edge, leave the test independent of how fast it runs).
TEST(MavlinkSigningTest, WallClockWindow) {
  const MavlinkSecretKey key = Key(7);
  MavlinkParser parser;
  parser.RequireSigning(key);  // wall clock
  const std::uint64_t now = MavlinkSigningTimestampNow();
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 0, now - kMavlinkSigningWindow / 2)).size(), 1u);
  EXPECT_EQ(FeedAll(&parser, SignedAt(key, 1, now - 3 * kMavlinkSigningWindow / 2)).size(), 0u);
  EXPECT_EQ(parser.stats().stale_timestamp, 1u);
  EXPECT_GE(parser.signing_timestamp(), now);
}

// An in-memory datagram pipe: what one end sends, the other receives.
struct Pipe {
  std::deque<Bytes> to_a, to_b;
};
class PipeEnd : public ByteTransport {
 public:
  PipeEnd(std::shared_ptr<Pipe> pipe, bool is_a) : pipe_(std::move(pipe)), is_a_(is_a) {}
  bool Send(const std::uint8_t* data, std::size_t size) override {
    (is_a_ ? pipe_->to_b : pipe_->to_a).emplace_back(data, data + size);
    return true;
  }
  std::size_t Receive(std::uint8_t* buffer, std::size_t capacity) override {
    std::deque<Bytes>& in = is_a_ ? pipe_->to_a : pipe_->to_b;
    if (in.empty()) return 0;
    const std::size_t n = std::min(capacity, in.front().size());
    std::memcpy(buffer, in.front().data(), n);
    in.pop_front();
    return n;
  }

 private:
  std::shared_ptr<Pipe> pipe_;
  bool is_a_;
};

// A link signs above the newest timestamp it accepted (the spec: "our next timestamp must be
// at least this timestamp"), so a peer whose clock is ahead never sees our frames as replayed.
TEST(MavlinkSigningTest, LinkSignsAboveTheNewestAcceptedTimestamp) {
  auto pipe = std::make_shared<Pipe>();
  MavlinkLinkParams params;
  params.signing_key = Key(8);
  MavlinkLink link(std::make_unique<PipeEnd>(pipe, true), params);
  PipeEnd peer(pipe, false);

  const std::uint64_t ahead = MavlinkSigningTimestampNow() + 1000 * kMavlinkSigningWindow;
  const Bytes from_peer = SignedAt(Key(8), 9, ahead, /*system_id=*/7);
  ASSERT_TRUE(peer.Send(from_peer.data(), from_peer.size()));
  EXPECT_EQ(link.Poll(0.0), 1);
  EXPECT_EQ(link.heartbeat().count, 1u);
  EXPECT_EQ(link.parser().signing_timestamp(), ahead);

  ASSERT_TRUE(link.Send(Heartbeat{}));
  std::uint8_t buffer[kMavlinkMaxFrameLength];
  const std::size_t n = peer.Receive(buffer, sizeof buffer);
  ASSERT_EQ(n, 12u + 9u + 13u);
  std::uint64_t timestamp = 0;
  for (std::size_t b = 0; b < 6; ++b) timestamp |= static_cast<std::uint64_t>(buffer[n - 12 + b]) << (8 * b);
  EXPECT_EQ(timestamp, ahead + 1);

  // A replay of the peer's frame and a stale new stream are dropped and counted by the link.
  ASSERT_TRUE(peer.Send(from_peer.data(), from_peer.size()));
  const Bytes stale = SignedAt(Key(8), 10, ahead - 2 * kMavlinkSigningWindow, 7);
  ASSERT_TRUE(peer.Send(stale.data(), stale.size()));
  EXPECT_EQ(link.Poll(1.0), 0);
  EXPECT_EQ(link.parser().stats().replayed, 1u);
  EXPECT_EQ(link.parser().stats().stale_timestamp, 1u);
  EXPECT_EQ(link.dropped(), 2u);
}

// Every bit flip of a signed frame is rejected, and the stream recovers.
TEST(MavlinkSigningTest, BitFlipsInSignedFrames) {
  MavlinkEncoder encoder(1, 1);
  encoder.EnableSigning(Key(3), 0, false);
  Heartbeat hb;
  hb.type = 2;
  const Bytes a = EncodeOne(&encoder, hb);
  const Bytes victim = EncodeOne(&encoder, hb);
  for (std::size_t bit = 0; bit < victim.size() * 8; ++bit) {
    MavlinkParser parser;
    parser.RequireSigning(Key(3), /*use_wall_clock=*/false);
    MavlinkEncoder later = MavlinkEncoder(1, 1);
    later.EnableSigning(Key(3), 0, false);
    later.set_signing_timestamp(100);
    Bytes stream = a;
    Bytes flipped = victim;
    flipped[bit / 8] = static_cast<std::uint8_t>(flipped[bit / 8] ^ (1u << (bit % 8)));
    Append(&stream, flipped);
    for (int i = 0; i < 12; ++i) Append(&stream, EncodeOne(&later, hb));
    const auto got = FeedAll(&parser, stream);
    ASSERT_EQ(got.size(), 13u) << "bit " << bit;
    EXPECT_GT(Rejections(parser.stats()), 0u);
  }
}

// Deterministic fuzz: mutated valid streams never crash the parser and never yield a frame
// whose checksum is wrong.
TEST(MavlinkParserTest, FuzzNeverDeliversABadFrame) {
  std::mt19937 rng(20240808);
  MavlinkEncoder encoder(1, 1);
  const auto frames = SampleFrames(&encoder, &rng, 24);
  MavlinkParser parser;
  std::uint64_t delivered = 0;
  for (int iteration = 0; iteration < 200000; ++iteration) {
    Bytes stream;
    const std::size_t first = rng() % frames.size();
    for (std::size_t k = 0; k < 3; ++k) Append(&stream, frames[(first + k) % frames.size()]);
    const int mutations = 1 + static_cast<int>(rng() % 4);
    for (int m = 0; m < mutations && !stream.empty(); ++m) {
      const std::size_t at = rng() % stream.size();
      switch (rng() % 6) {
        case 0: stream[at] = static_cast<std::uint8_t>(stream[at] ^ (1u << (rng() % 8))); break;
        case 1: stream[at] = static_cast<std::uint8_t>(rng()); break;
        case 2: stream.insert(stream.begin() + static_cast<std::ptrdiff_t>(at), static_cast<std::uint8_t>(rng())); break;
        case 3: stream.erase(stream.begin() + static_cast<std::ptrdiff_t>(at)); break;
        case 4: stream.resize(at); break;
        default: stream[at] = kMavlinkStx; break;
      }
    }
    std::size_t pos = 0;
    while (pos < stream.size()) {
      const std::size_t n = std::min<std::size_t>(1 + rng() % 64, stream.size() - pos);
      parser.Feed(stream.data() + pos, n, [&](const MavlinkFrame& f) {
        const MavlinkMessageInfo* info = FindMavlinkMessageInfo(f.message_id);
        ASSERT_NE(info, nullptr);
        ASSERT_LE(f.payload_length, info->max_length);
        Bytes wire;
        wire.reserve(kMavlinkMaxFrameLength);
        for (std::uint8_t b : {f.payload_length, f.incompat_flags, f.compat_flags, f.sequence,
                               f.system_id, f.component_id, static_cast<std::uint8_t>(f.message_id),
                               static_cast<std::uint8_t>(f.message_id >> 8),
                               static_cast<std::uint8_t>(f.message_id >> 16)}) {
          wire.push_back(b);
        }
        wire.insert(wire.end(), f.payload.begin(), f.payload.begin() + f.payload_length);
        std::uint16_t crc = ReferenceCrc(wire.data(), wire.size());
        crc = ReferenceCrc(&info->crc_extra, 1, crc);
        ASSERT_EQ(crc, f.checksum);
        for (std::size_t i = f.payload_length; i < f.payload.size(); ++i) ASSERT_EQ(f.payload[i], 0);
        ++delivered;
      });
      pos += n;
    }
  }
  const MavlinkParserStats& s = parser.stats();
  EXPECT_EQ(s.frames, delivered);
  EXPECT_GT(delivered, 200000u);  // most frames survive their stream's few mutations
  EXPECT_GT(s.bad_crc + s.truncated, 0u);
  EXPECT_GT(s.skipped_bytes, 0u);
}

}  // namespace
}  // namespace spinner::systems::hardware
