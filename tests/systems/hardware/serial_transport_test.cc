// SerialTransport over a pseudo-terminal pair (openpty): the transport opens the slave by
// its path, the test plays the flight controller on the master. Raw mode (every byte
// passes unchanged both ways), MAVLink frames split across reads, a full kernel buffer
// (no torn frames), and the error messages. Every wait is bounded.
#include "spinner/systems/hardware/serial_transport.h"

#include <fcntl.h>
#include <pty.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "spinner/systems/hardware/mavlink_frame.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::hardware {
namespace {

constexpr int kTries = 500;  // x 1 ms

void Nap() { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }

// A pty pair; the master is non-blocking.
struct Pty {
  Pty() {
    char name[128];
    if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) throw std::runtime_error("openpty failed");
    path = name;
    ::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  }
  ~Pty() {
    ::close(master);
    ::close(slave);
  }
  // Reads from the master until `n` bytes came or `tries` naps in a row found nothing,
  // flushing `flush` (the transport's pending bytes) before each read.
  std::vector<std::uint8_t> ReadMaster(std::size_t n, SerialTransport* flush = nullptr, int tries = kTries) const {
    std::vector<std::uint8_t> out;
    std::uint8_t buf[4096];
    for (int i = 0; i < tries && out.size() < n; ++i) {
      if (flush) flush->Flush();
      const ssize_t r = ::read(master, buf, sizeof(buf));
      if (r > 0) {
        out.insert(out.end(), buf, buf + r);
        i = 0;
      } else {
        Nap();
      }
    }
    return out;
  }
  int master = -1, slave = -1;
  std::string path;
};

SerialTransportParams On(const std::string& path, int baud = 921600) {
  SerialTransportParams p;
  p.device = path;
  p.baud = baud;
  return p;
}

TEST(SerialTransportTest, EveryByteValuePassesUnchangedBothWays) {
  Pty pty;
  SerialTransport serial(On(pty.path, 115200));
  std::vector<std::uint8_t> all(256);
  for (int i = 0; i < 256; ++i) all[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(i);
  // Master -> transport: no ICRNL, no ^C/^S/^Q/^D handling, no echo.
  ASSERT_EQ(::write(pty.master, all.data(), all.size()), 256);
  std::vector<std::uint8_t> got;
  std::uint8_t buf[64];
  for (int i = 0; i < kTries && got.size() < 256; ++i) {
    const std::size_t n = serial.Receive(buf, sizeof(buf));
    got.insert(got.end(), buf, buf + n);
    if (n == 0) Nap();
  }
  EXPECT_EQ(got, all);
  EXPECT_EQ(serial.Receive(buf, sizeof(buf)), 0u);  // nothing more, and no waiting
  EXPECT_TRUE(pty.ReadMaster(1, nullptr, 20).empty());  // nothing echoed
  // Transport -> master: no ONLCR ("\n" stays one byte).
  ASSERT_TRUE(serial.Send(all.data(), all.size()));
  EXPECT_EQ(pty.ReadMaster(256), all);
  EXPECT_EQ(serial.bytes_sent(), 256u);
  EXPECT_EQ(serial.bytes_received(), 256u);
}

TEST(SerialTransportTest, MavlinkFramesSplitAcrossReadsParseOnTheOtherEnd) {
  Pty pty;
  auto owned = std::make_unique<SerialTransport>(On(pty.path));
  SerialTransport* serial = owned.get();
  MavlinkLink link(std::move(owned));
  MavlinkEncoder fcu(1, 1);
  std::vector<std::uint8_t> stream;
  constexpr int kFrames = 200;
  for (int k = 0; k < kFrames; ++k) {
    HighresImu m;
    m.time_usec = 1000u * static_cast<unsigned>(k);
    m.xacc = 0.01f * k;
    m.zgyro = -0.5f * k;
    std::uint8_t frame[kMavlinkMaxFrameLength];
    const std::size_t n = fcu.Encode(m, frame);
    stream.insert(stream.end(), frame, frame + n);
  }
  // The FCU writes the stream in odd-sized pieces; the link polls between them, so most
  // frames reach it in two or more reads.
  std::mt19937 rng(5);
  std::size_t at = 0;
  int polls = 0;
  while (at < stream.size()) {
    const std::size_t piece = std::min<std::size_t>(1 + rng() % 23, stream.size() - at);
    ASSERT_EQ(::write(pty.master, stream.data() + at, piece), static_cast<ssize_t>(piece));
    at += piece;
    for (int i = 0; i < kTries && serial->bytes_received() < at; ++i) {
      link.Poll(0.0);
      ++polls;
      if (serial->bytes_received() < at) Nap();
    }
  }
  EXPECT_GT(polls, kFrames);
  EXPECT_EQ(serial->bytes_received(), stream.size());
  EXPECT_EQ(link.imu().count, static_cast<std::uint64_t>(kFrames));
  EXPECT_EQ(link.imu().message.time_usec, 1000u * (kFrames - 1));
  EXPECT_EQ(link.imu().message.zgyro, -0.5f * (kFrames - 1));
  EXPECT_EQ(link.dropped(), 0u);
  EXPECT_EQ(link.lost(), 0u);

  // And the other way: what the link sends parses on the master.
  for (int k = 0; k < 3; ++k) {
    HighresImu m;
    m.time_usec = 42u + static_cast<unsigned>(k);
    ASSERT_TRUE(link.Send(m));
  }
  MavlinkParser parser;
  int parsed = 0;
  for (int i = 0; i < kTries && parsed < 3; ++i) {
    const std::vector<std::uint8_t> back = pty.ReadMaster(1, nullptr, 1);
    parser.Feed(back.data(), back.size(), [&](const MavlinkFrame& f) {
      HighresImu m;
      ASSERT_TRUE(Decode(f, &m));
      EXPECT_EQ(m.time_usec, 42u + static_cast<unsigned>(parsed));
      ++parsed;
    });
  }
  EXPECT_EQ(parsed, 3);
  EXPECT_EQ(parser.stats().skipped_bytes + parser.stats().bad_crc, 0u);
}

TEST(SerialTransportTest, AFullBufferDropsWholeMessagesAndNeverTearsOne) {
  Pty pty;
  SerialTransport serial(On(pty.path));
  MavlinkEncoder encoder(1, 191);
  std::uint8_t frame[kMavlinkMaxFrameLength];
  int accepted = 0, refused = 0;
  std::size_t accepted_bytes = 0;
  // Nobody reads the master: the kernel's buffer fills up.
  for (int k = 0; k < 200000 && refused < 20; ++k) {
    HighresImu m;
    m.time_usec = static_cast<std::uint64_t>(k);
    const std::size_t n = encoder.Encode(m, frame);
    if (serial.Send(frame, n)) {
      ++accepted;
      accepted_bytes += n;
    } else {
      ++refused;
      encoder.set_sequence(static_cast<std::uint8_t>(encoder.sequence() - 1));  // not sent: reuse the seq
    }
  }
  ASSERT_EQ(refused, 20) << "the pty never filled";
  EXPECT_GT(accepted, 10);
  EXPECT_EQ(serial.send_dropped(), 20u);
  EXPECT_EQ(serial.torn_messages(), 0u);
  // Drain the master (flushing what the transport still holds) and parse.
  const std::vector<std::uint8_t> bytes = pty.ReadMaster(accepted_bytes, &serial);
  EXPECT_EQ(bytes.size(), accepted_bytes);
  EXPECT_EQ(serial.pending_bytes(), 0u);
  MavlinkParser parser;
  std::uint64_t last = 0;
  int parsed = 0;
  parser.Feed(bytes.data(), bytes.size(), [&](const MavlinkFrame& f) {
    HighresImu m;
    ASSERT_TRUE(Decode(f, &m));
    if (parsed > 0) {
      EXPECT_GT(m.time_usec, last);
    }
    last = m.time_usec;
    ++parsed;
  });
  EXPECT_EQ(parsed, accepted);
  EXPECT_EQ(parser.stats().bad_crc + parser.stats().truncated + parser.stats().skipped_bytes, 0u);
  EXPECT_EQ(parser.stats().lost, 0u);
  std::printf("pty filled after %d frames; %llu partial writes finished later\n", accepted,
              static_cast<unsigned long long>(serial.partial_writes()));
}

TEST(SerialTransportTest, ErrorsNameTheDeviceAndTheReason) {
  EXPECT_MESSAGE(SerialTransport(On("/dev/no-such-tty-here")), "/dev/no-such-tty-here",
                 "No such file or directory");
  EXPECT_MESSAGE(SerialTransport(On("/dev/null")), "/dev/null", "not a terminal");
  Pty pty;
  EXPECT_MESSAGE(SerialTransport(On(pty.path, 12345)), "baud", "12345", "921600", "115200");
  EXPECT_MESSAGE(SerialTransport(On("")), "device");
}

}  // namespace
}  // namespace spinner::systems::hardware
