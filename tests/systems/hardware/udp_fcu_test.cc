// The UDP transport and the FCU blocks over a MavlinkLink, on 127.0.0.1 with
// ephemeral ports. Every wait is bounded: at most kTries polls with short sleeps.
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <utility>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/hardware/fcu_blocks.h"
#include "spinner/systems/hardware/fcu_odometry_sink.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/udp_transport.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::hardware {
namespace {

using ::spinner::testing::MessageOf;

constexpr int kTries = 500;  // x 1 ms: a lost datagram fails the test in half a second

void Nap() { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }

// Receives one datagram, trying at most kTries times.
std::size_t ReceiveBounded(UdpTransport* t, std::uint8_t* buffer, std::size_t capacity) {
  for (int i = 0; i < kTries; ++i) {
    if (const std::size_t n = t->Receive(buffer, capacity)) return n;
    Nap();
  }
  return 0;
}

// Polls `link` until `done()` holds, at most kTries times.
template <typename Done>
bool PollUntil(MavlinkLink* link, double now, Done done) {
  for (int i = 0; i < kTries; ++i) {
    link->Poll(now);
    if (done()) return true;
    Nap();
  }
  return false;
}

// Runs a block's periodic discrete update once on its own context.
void Step(const LeafSystem& block, Context* context) {
  DiscreteValues next = context->get_discrete_state();
  block.periodic_events().at(0).discrete(*context, &next);
  context->get_mutable_discrete_state().SetFrom(next);
}

// Steps until output `port`[0] reaches `count`, at most kTries times (loopback delivery is
// normally immediate, so this is one step).
bool StepUntilCount(const LeafSystem& block, const OutputPort& port, double count, Context* context) {
  for (int i = 0; i < kTries; ++i) {
    Step(block, context);
    if (port.Eval(*context)[0] >= count) return true;
    Nap();
  }
  return false;
}

MavlinkSecretKey Key(std::uint8_t seed) {
  MavlinkSecretKey key;
  for (std::size_t i = 0; i < key.size(); ++i) key[i] = static_cast<std::uint8_t>(seed * 31 + i);
  return key;
}

// Two links on 127.0.0.1 that send to each other: the companion computer ("jetson", the
// blocks' side) and a test-side flight controller ("fcu").
struct LinkPair {
  std::shared_ptr<MavlinkLink> jetson;
  std::shared_ptr<MavlinkLink> fcu;
};

LinkPair MakePair(const MavlinkLinkParams& jetson_params = {}, MavlinkLinkParams fcu_params = {}) {
  auto fcu_transport = std::make_unique<UdpTransport>(UdpTransportParams{});
  UdpTransportParams jp;
  jp.remote_address = "127.0.0.1";
  jp.remote_port = fcu_transport->local_port();
  auto jetson_transport = std::make_unique<UdpTransport>(jp);
  fcu_transport->SetRemote("127.0.0.1", jetson_transport->local_port());
  fcu_params.component_id = 1;
  LinkPair pair;
  pair.jetson = std::make_shared<MavlinkLink>(std::move(jetson_transport), jetson_params);
  pair.fcu = std::make_shared<MavlinkLink>(std::move(fcu_transport), fcu_params);
  return pair;
}

// --- UdpTransport -------------------------------------------------------------------------

TEST(UdpTransportTest, TwoEphemeralSocketsExchangeFramesAndReplyToTheLastSender) {
  UdpTransport b(UdpTransportParams{});  // no remote: replies to whoever sent last
  ASSERT_GT(b.local_port(), 0);
  UdpTransportParams ap;
  ap.remote_address = "127.0.0.1";
  ap.remote_port = b.local_port();
  UdpTransport a(ap);
  ASSERT_GT(a.local_port(), 0);
  EXPECT_NE(a.local_port(), b.local_port());

  std::uint8_t buffer[kMavlinkMaxFrameLength];
  EXPECT_EQ(b.Receive(buffer, sizeof(buffer)), 0u);  // nothing there: returns at once
  EXPECT_FALSE(b.has_remote());
  EXPECT_FALSE(b.Send(buffer, 1));  // nobody to reply to yet
  EXPECT_EQ(b.send_dropped(), 1u);

  MavlinkEncoder encoder(1, 1);
  Heartbeat hb;
  hb.custom_mode = 0xA5A5A5A5u;
  std::uint8_t frame[kMavlinkMaxFrameLength];
  const std::size_t n = encoder.Encode(hb, frame);
  ASSERT_TRUE(a.Send(frame, n));
  ASSERT_EQ(ReceiveBounded(&b, buffer, sizeof(buffer)), n);
  EXPECT_EQ(std::memcmp(buffer, frame, n), 0);
  EXPECT_TRUE(b.has_remote());

  MavlinkParser parser;
  int heartbeats = 0;
  ASSERT_TRUE(b.Send(buffer, n));  // the reply goes to a
  const std::size_t m = ReceiveBounded(&a, buffer, sizeof(buffer));
  parser.Feed(buffer, m, [&](const MavlinkFrame& f) {
    Heartbeat out;
    ASSERT_TRUE(Decode(f, &out));
    EXPECT_EQ(out.custom_mode, 0xA5A5A5A5u);
    ++heartbeats;
  });
  EXPECT_EQ(heartbeats, 1);
  EXPECT_EQ(a.datagrams_sent(), 1u);
  EXPECT_EQ(a.datagrams_received(), 1u);

  // A datagram longer than the buffer is cut and counted.
  ASSERT_TRUE(a.Send(frame, n));
  EXPECT_EQ(ReceiveBounded(&b, buffer, 4), 4u);
  EXPECT_EQ(b.truncated_datagrams(), 1u);
}

TEST(UdpTransportTest, Ipv6Loopback) {
  UdpTransportParams bp;
  bp.bind_address = "::1";
  std::unique_ptr<UdpTransport> b;
  try {
    b = std::make_unique<UdpTransport>(bp);
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "no IPv6 loopback here: " << e.what();
  }
  UdpTransportParams ap = bp;
  ap.remote_address = "::1";
  ap.remote_port = b->local_port();
  UdpTransport a(ap);
  const std::uint8_t data[3] = {1, 2, 3};
  ASSERT_TRUE(a.Send(data, 3));
  std::uint8_t buffer[16];
  ASSERT_EQ(ReceiveBounded(b.get(), buffer, sizeof(buffer)), 3u);
  EXPECT_EQ(buffer[2], 3);
  ASSERT_TRUE(b->Send(data, 2));
  EXPECT_EQ(ReceiveBounded(&a, buffer, sizeof(buffer)), 2u);
}

TEST(UdpTransportTest, BadParametersAndBindErrorsAreNamed) {
  UdpTransportParams p;
  p.bind_address = "localhost-ish";
  EXPECT_MESSAGE(UdpTransport{p}, "bind_address", "localhost-ish");
  p = {};
  p.bind_port = 70000;
  EXPECT_MESSAGE(UdpTransport{p}, "bind_port", "70000");
  p = {};
  p.remote_address = "127.0.0.1";
  EXPECT_MESSAGE(UdpTransport{p}, "remote_port");
  p = {};
  p.remote_port = 5;
  EXPECT_MESSAGE(UdpTransport{p}, "remote_port", "remote_address");
  p = {};
  p.remote_address = "::1";
  p.remote_port = 14550;
  EXPECT_MESSAGE(UdpTransport{p}, "remote_address", "family");

  UdpTransport taken(UdpTransportParams{});
  p = {};
  p.bind_port = taken.local_port();
  const std::string message = MessageOf([&] { UdpTransport again(p); });
  EXPECT_NE(message.find("127.0.0.1:" + std::to_string(taken.local_port())), std::string::npos) << message;
  EXPECT_NE(message.find(std::strerror(EADDRINUSE)), std::string::npos) << message;
}

// SO_RCVBUF: a socket nobody reads for a while keeps what its buffer holds. 500 datagrams of
// 1,200 bytes (more than Linux's default ~200 KiB holds) all wait in a 4 MiB buffer. The grant
// is at least what was asked or net.core.rmem_max (the cap without CAP_NET_ADMIN; CI runs as
// root, where SO_RCVBUFFORCE passes the cap).
TEST(UdpTransportTest, AReceiveBufferHoldsADatagramBurstWhileNobodyReads) {
  UdpTransportParams p;
  p.receive_buffer_bytes = -1;
  EXPECT_MESSAGE(UdpTransport{p}, "receive_buffer_bytes", "-1");
  p.receive_buffer_bytes = 4 << 20;
  UdpTransport rx(p);
  long rmem_max = 0;
  if (FILE* f = std::fopen("/proc/sys/net/core/rmem_max", "r")) {
    if (std::fscanf(f, "%ld", &rmem_max) != 1) rmem_max = 0;
    std::fclose(f);
  }
  const long granted = rx.receive_buffer_bytes();
  EXPECT_GE(granted, std::min<long>(4 << 20, rmem_max)) << "rmem_max " << rmem_max;
  UdpTransportParams tp;
  tp.remote_address = "127.0.0.1";
  tp.remote_port = rx.local_port();
  UdpTransport tx(tp);
  std::uint8_t datagram[1200];
  for (int i = 0; i < 500; ++i) {
    std::memcpy(datagram, &i, sizeof(i));
    ASSERT_TRUE(tx.Send(datagram, sizeof(datagram))) << i;
  }
  int received = 0;
  bool in_order = true;
  std::uint8_t buffer[2048];
  for (int spins = 0; spins < 2000 && received < 500; ++spins) {
    const std::size_t n = rx.Receive(buffer, sizeof(buffer));
    if (n == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
      continue;
    }
    int index = -1;
    std::memcpy(&index, buffer, sizeof(index));
    if (index != received) in_order = false;  // one missing
    ++received;
  }
  if (granted >= (4 << 20)) {
    EXPECT_EQ(received, 500);
    EXPECT_TRUE(in_order);
  } else {
    std::printf("receive buffer capped at %ld bytes (rmem_max %ld, no CAP_NET_ADMIN): %d of 500 kept\n",
                granted, rmem_max, received);
  }
}

// A stranger on the FCU's port: 30 valid, unsigned HIGHRES_IMU frames of 20 rad/s from another
// port of 127.0.0.1 reach neither the IMU source nor the link's health (whose age is what the
// watchdog and the supervisor read); they are counted. Then the FCU's own frame is taken.
TEST(UdpTransportTest, AFixedRemoteAcceptsOnlyItsAddressAndCountsForeignDatagrams) {
  LinkPair pair = MakePair();
  auto& jetson = static_cast<UdpTransport&>(pair.jetson->transport());
  UdpTransportParams sp;
  sp.remote_address = "127.0.0.1";
  sp.remote_port = jetson.local_port();
  MavlinkLinkParams as_fcu;  // the FCU's ids: only the address gives the stranger away
  as_fcu.component_id = 1;
  auto stranger = std::make_shared<MavlinkLink>(std::make_unique<UdpTransport>(sp), as_fcu);
  const FcuImuSource imu(pair.jetson);
  const FcuLinkHealth health(pair.jetson);
  auto imu_context = imu.CreateDefaultContext();
  auto health_context = health.CreateDefaultContext();
  HighresImu forged;
  forged.xgyro = forged.ygyro = forged.zgyro = 20.0f;
  for (int i = 0; i < 30; ++i) ASSERT_TRUE(stranger->Send(forged));
  ASSERT_TRUE(PollUntil(pair.jetson.get(), 0.0, [&] { return jetson.foreign_datagrams() == 30; }));
  Step(imu, imu_context.get());
  Step(health, health_context.get());
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*imu_context)[0], 0.0);
  EXPECT_EQ(pair.jetson->frames(), 0u);
  EXPECT_EQ(jetson.datagrams_received(), 0u);
  const Eigen::VectorXd h = health.get_link_health_output_port().Eval(*health_context);
  EXPECT_EQ(h[FcuLinkHealth::kFrames], 0.0);
  EXPECT_EQ(h[FcuLinkHealth::kAge], std::numeric_limits<double>::infinity());

  HighresImu real;
  real.xgyro = 0.5f;
  ASSERT_TRUE(pair.fcu->Send(real));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 1.0, imu_context.get()));
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*imu_context)[0], 0.5);
  EXPECT_EQ(jetson.datagrams_received(), 1u);
  EXPECT_EQ(jetson.foreign_datagrams(), 30u);
}

TEST(UdpTransportTest, AFloodOfForeignDatagramsIsSkippedAFixedNumberAtATime) {
  UdpTransport peer(UdpTransportParams{});
  UdpTransportParams rp;
  rp.remote_address = "127.0.0.1";
  rp.remote_port = peer.local_port();
  UdpTransport receiver(rp);
  const int buffer_bytes = 1 << 20;  // room for the whole flood (loopback delivers at sendto)
  ASSERT_EQ(setsockopt(receiver.fd(), SOL_SOCKET, SO_RCVBUF, &buffer_bytes, sizeof(buffer_bytes)), 0);
  peer.SetRemote("127.0.0.1", receiver.local_port());
  UdpTransportParams sp;
  sp.remote_address = "127.0.0.1";
  sp.remote_port = receiver.local_port();
  UdpTransport stranger(sp);
  const std::uint8_t junk[1] = {7}, real[1] = {1};
  const int flood = UdpTransport::kMaxForeignPerReceive + 44;
  for (int i = 0; i < flood; ++i) ASSERT_TRUE(stranger.Send(junk, 1));
  ASSERT_TRUE(peer.Send(real, 1));
  std::uint8_t buffer[8];
  EXPECT_EQ(receiver.Receive(buffer, sizeof(buffer)), 0u);  // the cap, not the end of the queue
  EXPECT_EQ(receiver.foreign_datagrams(), static_cast<std::uint64_t>(UdpTransport::kMaxForeignPerReceive));
  ASSERT_EQ(receiver.Receive(buffer, sizeof(buffer)), 1u);
  EXPECT_EQ(buffer[0], 1);
  EXPECT_EQ(receiver.foreign_datagrams(), static_cast<std::uint64_t>(flood));
}

TEST(UdpTransportTest, LockToFirstSenderTakesTheFirstPeerOnly) {
  UdpTransportParams lp;
  lp.lock_to_first_sender = true;
  UdpTransport locked(lp);
  UdpTransportParams ap;
  ap.remote_address = "127.0.0.1";
  ap.remote_port = locked.local_port();
  UdpTransport first(ap), second(ap);
  const std::uint8_t one[] = {1}, two[] = {2};
  ASSERT_TRUE(first.Send(one, 1));
  std::uint8_t buffer[8];
  ASSERT_EQ(ReceiveBounded(&locked, buffer, sizeof(buffer)), 1u);
  EXPECT_EQ(buffer[0], 1);
  ASSERT_TRUE(second.Send(two, 1));
  ASSERT_TRUE(first.Send(one, 1));
  ASSERT_EQ(ReceiveBounded(&locked, buffer, sizeof(buffer)), 1u);  // the second's is skipped
  EXPECT_EQ(buffer[0], 1);
  EXPECT_EQ(locked.foreign_datagrams(), 1u);
  EXPECT_EQ(locked.datagrams_received(), 2u);
  // Replies go to the first sender.
  ASSERT_TRUE(locked.Send(two, 1));
  ASSERT_EQ(ReceiveBounded(&first, buffer, sizeof(buffer)), 1u);
  EXPECT_EQ(buffer[0], 2);
  EXPECT_EQ(second.Receive(buffer, sizeof(buffer)), 0u);
}

// --- FCU blocks ---------------------------------------------------------------------------

TEST(FcuImuSourceTest, DecodesHighresImuFieldExactly) {
  LinkPair pair = MakePair();
  const FcuImuSource imu(pair.jetson);
  auto context = imu.CreateDefaultContext();
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*context)[0], 0.0);
  EXPECT_EQ(imu.get_sample_age_output_port().Eval(*context)[0], std::numeric_limits<double>::infinity());

  HighresImu m;
  m.time_usec = 123456789;
  m.xacc = 0.125f;
  m.yacc = -9.80665f;
  m.zacc = 3.1e-3f;
  m.xgyro = -1.5f;
  m.ygyro = 0.333f;
  m.zgyro = 1e-7f;
  m.fields_updated = 0x3F;
  ASSERT_TRUE(pair.fcu->Send(m));
  context->SetTime(0.25);
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 1.0, context.get()));
  const Eigen::VectorXd gyro = imu.get_gyro_output_port().Eval(*context);
  const Eigen::VectorXd accel = imu.get_accel_output_port().Eval(*context);
  // HIGHRES_IMU's FRD turned into the flight stack's B (frd_to_flu, the default).
  EXPECT_EQ(gyro[0], static_cast<double>(m.xgyro));
  EXPECT_EQ(gyro[1], -static_cast<double>(m.ygyro));
  EXPECT_EQ(gyro[2], -static_cast<double>(m.zgyro));
  EXPECT_EQ(accel[0], static_cast<double>(m.xacc));
  EXPECT_EQ(accel[1], -static_cast<double>(m.yacc));
  EXPECT_EQ(accel[2], -static_cast<double>(m.zacc));
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*context)[0], 1.0);
  EXPECT_EQ(imu.get_sample_age_output_port().Eval(*context)[0], 0.0);

  // Nothing new: the outputs hold, the age grows.
  context->SetTime(0.75);
  Step(imu, context.get());
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*context)[0], static_cast<double>(m.xgyro));
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*context)[0], 1.0);
  EXPECT_EQ(imu.get_sample_age_output_port().Eval(*context)[0], 0.5);
}

TEST(FcuImuSourceTest, ANonFiniteSampleIsRejectedCountedAndTheLastOneKept) {
  LinkPair pair = MakePair();
  const FcuImuSource imu(pair.jetson);
  auto context = imu.CreateDefaultContext();
  HighresImu good;
  good.xgyro = 0.25f;
  ASSERT_TRUE(pair.fcu->Send(good));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 1.0, context.get()));
  HighresImu bad = good;
  bad.zacc = std::numeric_limits<float>::quiet_NaN();
  bad.xgyro = 3.0f;
  ASSERT_TRUE(pair.fcu->Send(bad));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_rejected_output_port(), 1.0, context.get()));
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*context)[0], 1.0);
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*context)[0], 0.25);
  Step(imu, context.get());  // the same message again is not rejected twice
  EXPECT_EQ(imu.get_rejected_output_port().Eval(*context)[0], 1.0);
  good.xgyro = 0.5f;
  ASSERT_TRUE(pair.fcu->Send(good));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 3.0, context.get()));  // the link's count
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*context)[0], 0.5);
  EXPECT_EQ(imu.get_rejected_output_port().Eval(*context)[0], 1.0);
}

TEST(FcuRpmSourceTest, DecodesEscStatusIndexZero) {
  LinkPair pair = MakePair();
  const FcuRpmSource rpm(pair.jetson);
  auto context = rpm.CreateDefaultContext();
  EscStatus other;
  other.index = 4;  // ESCs 4..7: not ours
  other.rpm = {1, 2, 3, 4};
  ASSERT_TRUE(pair.fcu->Send(other));
  EscStatus m;
  m.rpm = {15000, -120, 27999, 77};
  ASSERT_TRUE(pair.fcu->Send(m));
  ASSERT_TRUE(StepUntilCount(rpm, rpm.get_sample_count_output_port(), 1.0, context.get()));
  const Eigen::VectorXd y = rpm.get_rpm_output_port().Eval(*context);
  ASSERT_EQ(y.size(), 3);
  EXPECT_EQ(y[0], 15000.0);
  EXPECT_EQ(y[1], -120.0);
  EXPECT_EQ(y[2], 27999.0);
  EXPECT_EQ(rpm.get_sample_count_output_port().Eval(*context)[0], 1.0);
}

TEST(FcuMotorSinkTest, SendsNormalizedClampedControls) {
  LinkPair pair = MakePair();
  FcuMotorSinkParams p;
  p.max_rpm = 20000.0;
  p.target_system = 7;
  p.target_component = 9;
  const FcuMotorSink sink(pair.jetson, p);
  auto context = sink.CreateDefaultContext();
  context->SetTime(1.5);
  sink.get_rpm_cmd_input_port().FixValue(context.get(), Eigen::Vector3d(5000.0, 25000.0, -300.0));
  ASSERT_EQ(sink.periodic_events().size(), 1u);
  sink.periodic_events().at(0).publish(*context);
  const MavlinkLink& fcu = *pair.fcu;
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 1; }));
  const SetActuatorControlTarget& got = fcu.actuator_target().message;
  EXPECT_EQ(got.controls[0], 0.25f);
  EXPECT_EQ(got.controls[1], 1.0f);  // clamped
  EXPECT_EQ(got.controls[2], 0.0f);  // clamped
  for (std::size_t i = 3; i < 8; ++i) EXPECT_EQ(got.controls[i], 0.0f);
  EXPECT_EQ(got.time_usec, 1500000u);
  EXPECT_EQ(got.target_system, 7);
  EXPECT_EQ(got.target_component, 9);

  // A NaN command sends 0; an exact value goes out as its float.
  sink.get_rpm_cmd_input_port().FixValue(
      context.get(), Eigen::Vector3d(std::numeric_limits<double>::quiet_NaN(), 20000.0, 1234.5));
  ASSERT_TRUE(sink.SendCommand(*context));
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 2; }));
  EXPECT_EQ(fcu.actuator_target().message.controls[0], 0.0f);
  EXPECT_EQ(fcu.actuator_target().message.controls[1], 1.0f);
  EXPECT_EQ(fcu.actuator_target().message.controls[2], static_cast<float>(1234.5 / 20000.0));

  ASSERT_TRUE(sink.SendStop(2.0));
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 3; }));
  for (float c : fcu.actuator_target().message.controls) EXPECT_EQ(c, 0.0f);
  EXPECT_EQ(fcu.actuator_target().message.time_usec, 2000000u);
}

TEST(FcuMotorSinkTest, WaitForFirstFrameSendsNothingBeforeTheFcuIsHeard) {
  LinkPair pair = MakePair();
  FcuMotorSinkParams p;
  p.wait_for_first_frame = true;
  const FcuMotorSink sink(pair.jetson, p);
  auto context = sink.CreateDefaultContext();
  sink.get_rpm_cmd_input_port().FixValue(context.get(), Eigen::Vector3d(14000.0, 14000.0, 14000.0));
  EXPECT_FALSE(sink.SendCommand(*context));
  sink.periodic_events().at(0).publish(*context);
  ASSERT_TRUE(sink.SendStop(0.0));  // the stop is never held back
  const MavlinkLink& fcu = *pair.fcu;
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 1; }));
  for (float c : fcu.actuator_target().message.controls) EXPECT_EQ(c, 0.0f);
  ASSERT_TRUE(pair.fcu->Send(Heartbeat{}));
  ASSERT_TRUE(PollUntil(pair.jetson.get(), 0.0, [&] { return pair.jetson->frames() == 1; }));
  ASSERT_TRUE(sink.SendCommand(*context));
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 2; }));
  EXPECT_EQ(fcu.actuator_target().message.controls[0], 0.5f);
}

TEST(FcuMotorSinkTest, AKeyedReceiverRejectsUnsignedAndWronglySignedCommands) {
  MavlinkLinkParams keyed;
  keyed.signing_key = Key(1);
  {
    LinkPair pair = MakePair(/*jetson=*/{}, /*fcu=*/keyed);  // the sink does not sign
    const FcuMotorSink sink(pair.jetson);
    auto context = sink.CreateDefaultContext();
    sink.get_rpm_cmd_input_port().FixValue(context.get(), Eigen::Vector3d(14000.0, 14000.0, 14000.0));
    sink.periodic_events().at(0).publish(*context);
    const MavlinkLink& fcu = *pair.fcu;
    ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.parser().stats().unsigned_rejected == 1; }));
    EXPECT_EQ(fcu.actuator_target().count, 0u);
    EXPECT_EQ(fcu.frames(), 0u);
    EXPECT_EQ(fcu.dropped(), 1u);
  }
  {
    MavlinkLinkParams intruder;
    intruder.signing_key = Key(2);
    LinkPair pair = MakePair(intruder, keyed);
    const FcuMotorSink sink(pair.jetson);
    auto context = sink.CreateDefaultContext();
    sink.get_rpm_cmd_input_port().FixValue(context.get(), Eigen::Vector3d(14000.0, 14000.0, 14000.0));
    sink.periodic_events().at(0).publish(*context);
    const MavlinkLink& fcu = *pair.fcu;
    ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.parser().stats().bad_signature == 1; }));
    EXPECT_EQ(fcu.actuator_target().count, 0u);
  }
  {
    LinkPair pair = MakePair(keyed, keyed);
    const FcuMotorSink sink(pair.jetson);
    auto context = sink.CreateDefaultContext();
    sink.get_rpm_cmd_input_port().FixValue(context.get(), Eigen::Vector3d(14000.0, 14000.0, 14000.0));
    sink.periodic_events().at(0).publish(*context);
    const MavlinkLink& fcu = *pair.fcu;
    ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.actuator_target().count == 1; }));
    EXPECT_EQ(fcu.actuator_target().message.controls[0], 0.5f);
    EXPECT_EQ(fcu.dropped(), 0u);
  }
}

TEST(FcuImuSourceTest, WithoutTheFrameConversionValuesAreAsSent) {
  LinkPair pair = MakePair();
  FcuImuSourceParams params;
  params.frd_to_flu = false;
  const FcuImuSource imu(pair.jetson, params);
  auto context = imu.CreateDefaultContext();
  HighresImu m;
  m.zacc = -9.80665f;  // FRD at rest: the specific force points up, -z
  m.ygyro = 0.5f;
  ASSERT_TRUE(pair.fcu->Send(m));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 1.0, context.get()));
  EXPECT_EQ(imu.get_accel_output_port().Eval(*context)[2], static_cast<double>(m.zacc));
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*context)[1], static_cast<double>(m.ygyro));
}

TEST(FcuImuSourceTest, WithSigningOnlyCorrectlySignedFramesReachTheOutputs) {
  MavlinkLinkParams keyed;
  keyed.signing_key = Key(1);
  auto fcu_transport = std::make_unique<UdpTransport>(UdpTransportParams{});
  const int fcu_port = fcu_transport->local_port();
  UdpTransportParams jp;
  jp.remote_address = "127.0.0.1";
  jp.remote_port = fcu_port;
  auto jetson_transport = std::make_unique<UdpTransport>(jp);
  const int jetson_port = jetson_transport->local_port();
  auto jetson = std::make_shared<MavlinkLink>(std::move(jetson_transport), keyed);
  const FcuImuSource imu(jetson);
  const FcuLinkHealth health(jetson);
  auto imu_context = imu.CreateDefaultContext();
  auto health_context = health.CreateDefaultContext();

  UdpTransport& sender = *fcu_transport;  // from the FCU's address: only the signature is wrong
  sender.SetRemote("127.0.0.1", jetson_port);
  HighresImu m;
  m.xgyro = 2.0f;
  std::uint8_t frame[kMavlinkMaxFrameLength];

  MavlinkEncoder plain(1, 1);  // unsigned
  ASSERT_TRUE(sender.Send(frame, plain.Encode(m, frame)));
  MavlinkEncoder wrong(1, 1);
  wrong.EnableSigning(Key(2), 0);
  ASSERT_TRUE(sender.Send(frame, wrong.Encode(m, frame)));
  const MavlinkLink& link = *jetson;
  ASSERT_TRUE(PollUntil(jetson.get(), 0.0, [&] { return link.dropped() == 2; }));
  Step(imu, imu_context.get());
  Step(health, health_context.get());
  EXPECT_EQ(imu.get_sample_count_output_port().Eval(*imu_context)[0], 0.0);
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*imu_context)[0], 0.0);
  const Eigen::VectorXd h = health.get_link_health_output_port().Eval(*health_context);
  EXPECT_EQ(h[FcuLinkHealth::kFrames], 0.0);
  EXPECT_EQ(h[FcuLinkHealth::kDropped], 2.0);
  EXPECT_EQ(link.parser().stats().unsigned_rejected, 1u);
  EXPECT_EQ(link.parser().stats().bad_signature, 1u);

  MavlinkEncoder right(1, 1);
  right.EnableSigning(Key(1), 0);
  ASSERT_TRUE(sender.Send(frame, right.Encode(m, frame)));
  ASSERT_TRUE(StepUntilCount(imu, imu.get_sample_count_output_port(), 1.0, imu_context.get()));
  EXPECT_EQ(imu.get_gyro_output_port().Eval(*imu_context)[0], 2.0);
  Step(health, health_context.get());
  EXPECT_EQ(health.get_link_health_output_port().Eval(*health_context)[FcuLinkHealth::kFrames], 1.0);
}

TEST(FcuLinkHealthTest, AgeGrowsWhileNothingArrives) {
  LinkPair pair = MakePair();
  const FcuLinkHealth health(pair.jetson);
  auto context = health.CreateDefaultContext();
  const OutputPort& out = health.get_link_health_output_port();
  Step(health, context.get());
  EXPECT_EQ(out.Eval(*context)[FcuLinkHealth::kAge], std::numeric_limits<double>::infinity());

  ASSERT_TRUE(pair.fcu->Send(Heartbeat{}));
  context->SetTime(0.125);
  Step(health, context.get());
  for (int i = 0; i < kTries && out.Eval(*context)[FcuLinkHealth::kFrames] < 1.0; ++i) {
    Nap();
    Step(health, context.get());
  }
  ASSERT_EQ(out.Eval(*context)[FcuLinkHealth::kFrames], 1.0);
  EXPECT_EQ(out.Eval(*context)[FcuLinkHealth::kAge], 0.0);
  EXPECT_EQ(pair.jetson->heartbeat().count, 1u);

  double previous = 0.0;
  for (double t : {0.25, 0.5, 1.0}) {
    context->SetTime(t);
    Step(health, context.get());
    const double age = out.Eval(*context)[FcuLinkHealth::kAge];
    EXPECT_EQ(age, t - 0.125);
    EXPECT_GT(age, previous);
    previous = age;
  }
  EXPECT_EQ(out.Eval(*context)[FcuLinkHealth::kDropped], 0.0);
  // Garbage counts as dropped and does not refresh the age.
  // A whole HEARTBEAT-sized frame with a wrong checksum.
  const std::uint8_t junk[21] = {0xFD, 9, 0, 0, 0, 1, 1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 0xAA, 0xBB};
  ASSERT_TRUE(pair.fcu->transport().Send(junk, sizeof(junk)));
  context->SetTime(1.5);
  for (int i = 0; i < kTries && out.Eval(*context)[FcuLinkHealth::kDropped] < 1.0; ++i) {
    Step(health, context.get());
    if (out.Eval(*context)[FcuLinkHealth::kDropped] < 1.0) Nap();
  }
  EXPECT_GE(out.Eval(*context)[FcuLinkHealth::kDropped], 1.0);
  EXPECT_EQ(out.Eval(*context)[FcuLinkHealth::kAge], 1.5 - 0.125);
}

TEST(FcuHeartbeatSinkTest, SendsHeartbeats) {
  LinkPair pair = MakePair();
  const FcuHeartbeatSink heartbeat(pair.jetson);
  auto context = heartbeat.CreateDefaultContext();
  heartbeat.periodic_events().at(0).publish(*context);
  const MavlinkLink& fcu = *pair.fcu;
  ASSERT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return fcu.heartbeat().count == 1; }));
  EXPECT_EQ(fcu.heartbeat().message.type, 18);
  EXPECT_EQ(fcu.heartbeat().message.autopilot, 8);
  EXPECT_EQ(fcu.heartbeat().message.system_status, 4);
  EXPECT_EQ(fcu.heartbeat().message.mavlink_version, 3);
  EXPECT_EQ(fcu.heartbeat().system_id, 1);
  EXPECT_EQ(fcu.heartbeat().component_id, 191);
}

TEST(FcuBlocksTest, BadParametersAreNamed) {
  LinkPair pair = MakePair();
  FcuImuSourceParams ip;
  ip.rate_hz = 0.0;
  EXPECT_MESSAGE(FcuImuSource(pair.jetson, ip), "FcuImuSource", "rate_hz");
  EXPECT_MESSAGE(FcuImuSource(nullptr), "FcuImuSource", "link");
  FcuRpmSourceParams rp;
  rp.num_rotors = 5;
  EXPECT_MESSAGE(FcuRpmSource(pair.jetson, rp), "FcuRpmSource", "num_rotors", "5");
  FcuMotorSinkParams mp;
  mp.max_rpm = -1.0;
  EXPECT_MESSAGE(FcuMotorSink(pair.jetson, mp), "FcuMotorSink", "max_rpm", "-1");
  mp = {};
  mp.num_rotors = 0;
  EXPECT_MESSAGE(FcuMotorSink(pair.jetson, mp), "FcuMotorSink", "num_rotors");
  mp = {};
  mp.rate_hz = std::numeric_limits<double>::quiet_NaN();
  EXPECT_MESSAGE(FcuMotorSink(pair.jetson, mp), "FcuMotorSink", "rate_hz");
  FcuHeartbeatSinkParams hp;
  hp.rate_hz = -1.0;
  EXPECT_MESSAGE(FcuHeartbeatSink(pair.jetson, hp), "FcuHeartbeatSink", "rate_hz");
  FcuLinkHealthParams lp;
  lp.rate_hz = 0.0;
  EXPECT_MESSAGE(FcuLinkHealth(pair.jetson, lp), "FcuLinkHealth", "rate_hz");
  MavlinkLinkParams kp;
  kp.max_datagrams_per_poll = 0;
  EXPECT_MESSAGE(MavlinkLink(std::make_unique<UdpTransport>(UdpTransportParams{}), kp),
                 "MavlinkLink", "max_datagrams_per_poll");
  EXPECT_MESSAGE(MavlinkLink(nullptr), "MavlinkLink", "transport");
}

}  // namespace
}  // namespace spinner::systems::hardware

// --- FcuOdometrySink -----------------------------------------------------------------------

namespace spinner::systems::hardware {
namespace {

TEST(FcuOdometrySinkTest, SendsTheEstimateInNedAndFrd) {
  LinkPair pair = MakePair();
  FcuOdometrySink sink(pair.jetson);
  auto context = sink.CreateDefaultContext();
  const double c = std::sqrt(0.5);
  vehicle::BodyState x;  // yawed 90 deg, moving along x_W
  x.p_W = Eigen::Vector3d(1, 2, 3);
  x.q_WB = Eigen::Quaterniond(c, 0, 0, c);
  x.v_W = Eigen::Vector3d(1, 0, 0);
  x.w_B = Eigen::Vector3d(0.1, 0.2, 0.3);
  sink.get_estimate_input_port().FixValue(context.get(), Eigen::VectorXd(x.ToVector()));
  context->SetTime(2.5);
  const Odometry m = sink.MakeOdometry(*context);
  EXPECT_EQ(m.time_usec, 2500000u);
  EXPECT_FLOAT_EQ(m.x, 1.0f);
  EXPECT_FLOAT_EQ(m.y, -2.0f);
  EXPECT_FLOAT_EQ(m.z, -3.0f);
  // F Rz(90 deg) F = Rz(-90 deg); the sign of a quaternion is free.
  const double s = m.q[0] >= 0 ? 1.0 : -1.0;
  EXPECT_NEAR(s * m.q[0], c, 1e-6);
  EXPECT_NEAR(s * m.q[1], 0.0, 1e-6);
  EXPECT_NEAR(s * m.q[2], 0.0, 1e-6);
  EXPECT_NEAR(s * m.q[3], -c, 1e-6);
  // v_B = Rz(-90) (1, 0, 0) = (0, -1, 0), in FRD (0, 1, 0).
  EXPECT_NEAR(m.vx, 0.0, 1e-6);
  EXPECT_NEAR(m.vy, 1.0, 1e-6);
  EXPECT_NEAR(m.vz, 0.0, 1e-6);
  EXPECT_FLOAT_EQ(m.rollspeed, 0.1f);
  EXPECT_FLOAT_EQ(m.pitchspeed, -0.2f);
  EXPECT_FLOAT_EQ(m.yawspeed, -0.3f);
  EXPECT_EQ(m.frame_id, 1);
  EXPECT_EQ(m.child_frame_id, 12);
  EXPECT_TRUE(std::isnan(m.pose_covariance[0]));
  // The publish sends it; a NaN estimate is skipped.
  sink.periodic_events().at(0).publish(*context);
  EXPECT_TRUE(PollUntil(pair.fcu.get(), 0.0, [&] { return pair.fcu->frames() >= 1; }));
  x.p_W.x() = std::nan("");
  sink.get_estimate_input_port().FixValue(context.get(), Eigen::VectorXd(x.ToVector()));
  sink.periodic_events().at(0).publish(*context);
  EXPECT_EQ(sink.skipped(), 1u);
  EXPECT_NE(MessageOf([&] { FcuOdometrySink bad(pair.jetson, FcuOdometrySinkParams{0.0}); }).find("rate_hz"),
            std::string::npos);
}

}  // namespace
}  // namespace spinner::systems::hardware
