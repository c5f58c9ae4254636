// LiveStream against the independent test client: the manifest first, then each record as
// docs/replay.md's live message (u8 code, three zero bytes, the payload), byte for byte, also
// across its ring's wrap; two clients; a client that never reads (every Write() returns, the
// drops are counted, a second client is served); a client that leaves mid-stream; a record too
// large for a slot; Write() allocates nothing; the checks of the manifest, payload and params.
#include "spinner/viewer/live_stream.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/viewer/ws_test_client.h"

namespace spinner::viewer {
namespace {

using Bytes = std::vector<std::uint8_t>;
using testing::WsTestClient;

const char kManifest[] = R"({"format": "spinner-replay", "version": 1, "study": "fly", "live": true,
  "layers": {"poses": {"file": "poses.bin", "records": 0, "bytes": 0}}})";

template <typename F>
bool Eventually(F predicate, double timeout_s = 5.0) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return predicate();
}

void Put(Bytes& b, std::size_t at, const void* v, std::size_t n) { std::memcpy(b.data() + at, v, n); }

// A poses record (104 bytes): f64 t, then 24 f32 values derived from k.
Bytes PoseRecord(int k) {
  Bytes b(104, 0);
  const double t = 0.01 * k;
  Put(b, 0, &t, 8);
  for (int i = 0; i < 24; ++i) {
    const float v = static_cast<float>(k) + 0.125f * static_cast<float>(i);
    Put(b, 8 + 4 * static_cast<std::size_t>(i), &v, 4);
  }
  return b;
}

// A frames record of n points (docs/replay.md): 40 bytes of header, i16 raw and de-skewed
// coordinates and u16 times, zero-padded to a multiple of 4.
Bytes FrameRecord(int k, std::uint32_t n) {
  const std::size_t bytes = (40 + 14 * static_cast<std::size_t>(n) + 3) / 4 * 4;
  Bytes b(bytes, 0);
  const double t = 0.1 * k, t_start = t - 0.1;
  const std::uint32_t index = static_cast<std::uint32_t>(k);
  const float origin_scale[4] = {1.0f, 2.0f, 3.0f, 0.001f};
  Put(b, 0, &t, 8);
  Put(b, 8, &t_start, 8);
  Put(b, 16, &n, 4);
  Put(b, 20, &index, 4);
  Put(b, 24, origin_scale, 16);
  for (std::size_t i = 40; i < 40 + 14 * static_cast<std::size_t>(n); ++i) {
    b[i] = static_cast<std::uint8_t>(i * 7 + static_cast<std::size_t>(k));
  }
  return b;
}

// The live message docs/replay.md defines for a record.
Bytes Message(Layer layer, const Bytes& payload) {
  Bytes m(4 + payload.size(), 0);
  m[0] = static_cast<std::uint8_t>(layer);
  std::copy(payload.begin(), payload.end(), m.begin() + 4);
  return m;
}

// Handshake and the manifest.
void Join(WsTestClient& c, const LiveStream& s, int clients_after) {
  ASSERT_TRUE(c.Handshake());
  auto manifest = c.ReadFrame(5.0);
  ASSERT_TRUE(manifest.has_value());
  EXPECT_EQ(manifest->opcode, 0x1);
  EXPECT_EQ(manifest->text(), kManifest);
  ASSERT_TRUE(Eventually([&] { return s.counters().clients_connected == clients_after; }));
}

void ExpectRecord(WsTestClient& c, const Bytes& expected, const std::string& what) {
  auto m = c.ReadFrame(5.0);
  ASSERT_TRUE(m.has_value()) << what;
  EXPECT_EQ(m->opcode, 0x2) << what;
  EXPECT_TRUE(m->payload == expected) << what << ": " << m->payload.size() << " bytes, expected "
                                      << expected.size();
}

TEST(LiveStreamTest, ManifestThenRecordsByteIdenticalAcrossTheRingsWrap) {
  LiveStreamParams p;
  p.max_record_bytes = 32768;
  p.queue_bytes = 65536;  // two 2000-point frames: the ring wraps every other frame
  LiveStream s(kManifest, p);
  EXPECT_EQ(s.url(), "ws://127.0.0.1:" + std::to_string(s.port()) + "/live");
  WsTestClient c(s.port());
  Join(c, s, 1);
  for (int k = 0; k < 20; ++k) {
    const Bytes pose = PoseRecord(k), frame = FrameRecord(k, 2000);
    ASSERT_EQ(frame.size(), 28040u);
    s.Write(Layer::kPoses, pose.data(), pose.size());
    s.Write(Layer::kFrames, frame.data(), frame.size());
    ExpectRecord(c, Message(Layer::kPoses, pose), "pose " + std::to_string(k));
    ExpectRecord(c, Message(Layer::kFrames, frame), "frame " + std::to_string(k));
  }
  const LiveStreamCounters n = s.counters();
  EXPECT_EQ(n.records_written, 40u);
  EXPECT_TRUE(Eventually([&] { return s.counters().records_sent == 40u; }));
  EXPECT_EQ(n.dropped_queue_full, 0u);
  EXPECT_EQ(n.dropped_too_large, 0u);
}

TEST(LiveStreamTest, TwoClientsGetTheSameStream) {
  LiveStream s(kManifest);
  WsTestClient a(s.port()), b(s.port());
  Join(a, s, 1);
  Join(b, s, 2);
  std::vector<Bytes> sent;
  for (int k = 0; k < 100; ++k) {
    sent.push_back(k % 10 == 0 ? FrameRecord(k, 500) : PoseRecord(k));
    s.Write(k % 10 == 0 ? Layer::kFrames : Layer::kPoses, sent.back().data(), sent.back().size());
  }
  for (WsTestClient* c : {&a, &b}) {
    for (int k = 0; k < 100; ++k) {
      ExpectRecord(*c, Message(k % 10 == 0 ? Layer::kFrames : Layer::kPoses, sent[static_cast<std::size_t>(k)]),
                   "record " + std::to_string(k));
    }
  }
  EXPECT_TRUE(Eventually([&] { return s.counters().records_sent == 200u; }));
}

TEST(LiveStreamTest, AClientThatNeverReadsLosesRecordsNotTheWriter) {
  LiveStreamParams p;
  p.queue_bytes = 1u << 20;
  p.server.send_buffer_bytes = 65536;
  LiveStream s(kManifest, p);
  WsTestClient stuck(s.port());
  stuck.SetReceiveBuffer(65536);
  ASSERT_TRUE(stuck.Handshake());  // reads the 101, then nothing ever again
  ASSERT_TRUE(Eventually([&] { return s.counters().clients_connected == 1; }));
  // 3000 frame records (84 MB) into a 1 MiB ring and two 64 KiB socket buffers.
  const int kFrames = 3000;
  int returned = 0;
  for (int k = 0; k < kFrames; ++k) {
    const Bytes frame = FrameRecord(k, 2000);
    s.Write(Layer::kFrames, frame.data(), frame.size());
    ++returned;
  }
  EXPECT_EQ(returned, kFrames);
  LiveStreamCounters n = s.counters();
  EXPECT_EQ(n.records_written, static_cast<std::uint64_t>(kFrames));
  EXPECT_GT(n.dropped_queue_full, 2000u);
  EXPECT_LE(n.records_sent + n.dropped_queue_full, static_cast<std::uint64_t>(kFrames));

  // Poses fill what room the frames left in the stuck client's ring (its socket takes nothing).
  const std::uint64_t frames_dropped = n.dropped_queue_full;
  for (int k = 0; k < 100000 && s.counters().dropped_queue_full == frames_dropped; ++k) {
    const Bytes pose = PoseRecord(k);
    s.Write(Layer::kPoses, pose.data(), pose.size());
  }
  ASSERT_GT(s.counters().dropped_queue_full, frames_dropped);

  // A second client is served in full while the first stays stuck.
  WsTestClient reader(s.port());
  Join(reader, s, 2);
  const std::uint64_t full_before = s.counters().dropped_queue_full;
  for (int k = 0; k < 200; ++k) {
    const Bytes pose = PoseRecord(k);
    s.Write(Layer::kPoses, pose.data(), pose.size());
    ExpectRecord(reader, Message(Layer::kPoses, pose), "pose " + std::to_string(k));
  }
  // The reader got all 200; the stuck client's full ring dropped them (all but the few its
  // socket may still have taken as the kernel reclaimed buffer space).
  const std::uint64_t dropped = s.counters().dropped_queue_full - full_before;
  EXPECT_GT(dropped, 100u);
  EXPECT_LE(dropped, 200u);
  EXPECT_EQ(s.counters().clients_connected, 2);
}

TEST(LiveStreamTest, AClientThatLeavesMidStream) {
  LiveStream s(kManifest);
  auto leaver = std::make_unique<WsTestClient>(s.port());
  WsTestClient stayer(s.port());
  Join(*leaver, s, 1);
  Join(stayer, s, 2);
  for (int k = 0; k < 10; ++k) {
    const Bytes pose = PoseRecord(k);
    s.Write(Layer::kPoses, pose.data(), pose.size());
  }
  for (int k = 0; k < 3; ++k) ExpectRecord(*leaver, Message(Layer::kPoses, PoseRecord(k)), "leaver");
  leaver.reset();  // TCP close without a Close frame
  for (int k = 10; k < 1000; ++k) {
    const Bytes pose = PoseRecord(k);
    s.Write(Layer::kPoses, pose.data(), pose.size());
  }
  for (int k = 0; k < 1000; ++k) ExpectRecord(stayer, Message(Layer::kPoses, PoseRecord(k)), "stayer");
  ASSERT_TRUE(Eventually([&] { return s.counters().clients_connected == 1; }));
  const LiveStreamCounters n = s.counters();
  // The leaver's copies: sent, or dropped (still queued when it left, or its ring full).
  EXPECT_EQ(n.records_written, 1000u);
  EXPECT_GE(n.records_sent, 1003u);
  EXPECT_LE(n.records_sent + n.dropped_disconnected + n.dropped_queue_full, 2000u);
  // Its slot is reused: a new client starts with the manifest and the records after it.
  WsTestClient next(s.port());
  Join(next, s, 2);
  const Bytes pose = PoseRecord(5000);
  s.Write(Layer::kPoses, pose.data(), pose.size());
  ExpectRecord(next, Message(Layer::kPoses, pose), "next");
}

TEST(LiveStreamTest, ARecordLargerThanASlotIsDroppedAndCounted) {
  LiveStreamParams p;
  p.max_record_bytes = 1024;
  p.queue_bytes = 8192;
  LiveStream s(kManifest, p);
  WsTestClient c(s.port());
  Join(c, s, 1);
  const Bytes big = FrameRecord(1, 100), small = PoseRecord(2);  // 1440 bytes, 104 bytes
  s.Write(Layer::kFrames, big.data(), big.size());
  s.Write(Layer::kPoses, small.data(), small.size());
  ExpectRecord(c, Message(Layer::kPoses, small), "the pose after the dropped frame");
  EXPECT_EQ(s.counters().dropped_too_large, 1u);
  EXPECT_EQ(s.counters().records_written, 2u);
}

TEST(LiveStreamTest, WriteAllocatesNothing) {
  LiveStream s(kManifest);
  WsTestClient c(s.port());
  Join(c, s, 1);
  const Bytes pose = PoseRecord(1), frame = FrameRecord(1, 2000);
  long allocations = 0;
  {
    spinner::testing::CountAllocations count;
    for (int k = 0; k < 100; ++k) {
      s.Write(Layer::kPoses, pose.data(), pose.size());
      s.Write(Layer::kFrames, frame.data(), frame.size());
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(s.counters().records_written, 200u);
}

TEST(LiveStreamTest, ChecksTheManifestThePayloadAndTheParams) {
  EXPECT_MESSAGE(LiveStream("not json"), "manifest is not JSON");
  EXPECT_MESSAGE(LiveStream(R"({"format": "x", "live": true})"), "\"format\"", "spinner-replay");
  EXPECT_MESSAGE(LiveStream(R"({"format": "spinner-replay"})"), "\"live\": true");
  LiveStreamParams p;
  p.max_record_bytes = 30;
  EXPECT_MESSAGE(LiveStream(kManifest, p), "max_record_bytes", "30");
  p = {};
  p.queue_bytes = p.max_record_bytes;
  EXPECT_MESSAGE(LiveStream(kManifest, p), "queue_bytes", "8 + max_record_bytes");
  p = {};
  p.server.port = -2;
  EXPECT_MESSAGE(LiveStream(kManifest, p), "port", "-2");

  LiveStream s(kManifest);
  const Bytes odd(13, 0);
  EXPECT_MESSAGE(s.Write(Layer::kHorizon, odd.data(), odd.size()), "horizon", "13 bytes", "multiple of 4");
  EXPECT_MESSAGE(s.Write(Layer::kPoses, nullptr, 104), "poses", "null");
  EXPECT_MESSAGE(s.Write(Layer::kPoses, odd.data(), 4), "f64 time");
  EXPECT_EQ(s.counters().records_written, 0u);
}

}  // namespace
}  // namespace spinner::viewer
