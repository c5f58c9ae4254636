// The Livox SDK2 control plane: the command frame and its payloads against known answers
// computed by an independent implementation (python3's struct, binascii.crc_hqx(data, 0xFFFF)
// for the CRC-16/CCITT-FALSE and binascii.crc32 for the CRC-32), bad frames rejected by
// reason, the parameter checks, and the host's client against the emulated sensor on
// 127.0.0.1 (ephemeral ports, bounded loops): discovery, the hosts and the work mode, a
// refusal, and no sensor at all.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include "spinner/systems/hardware/livox_control.h"
#include "spinner/systems/hardware/livox_sensor_control.h"
#include "spinner/systems/hardware/udp_transport.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/hex.h"

namespace spinner::systems::hardware {
namespace {

using ::spinner::testing::FromHex;

using Bytes = std::vector<std::uint8_t>;

TEST(LivoxControlCodecTest, Crc16CheckValue) {
  const char* s = "123456789";
  // binascii.crc_hqx(b"123456789", 0xFFFF) == 0x29B1 (the CCITT-FALSE check value).
  EXPECT_EQ(LivoxCrc16(reinterpret_cast<const std::uint8_t*>(s), 9), 0x29B1);
}

TEST(LivoxControlCodecTest, DiscoveryRequestKnownAnswer) {
  LivoxCommandHeader h;
  h.seq_num = 1;
  h.cmd_id = kLivoxCmdDiscovery;
  // struct.pack('<BBHIHBB6s', 0xAA, 0, 24, 1, 0, 0, 0, zeros) + crc_hqx of it (0x1FA9) + crc32 0.
  EXPECT_EQ(EncodeLivoxCommand(h, {}), FromHex("aa0018000100000000000000000000000000a91f00000000"));
}

TEST(LivoxControlCodecTest, ParameterConfigurationKnownAnswer) {
  LivoxCommandHeader h;
  h.seq_num = 0x12345678;
  h.cmd_id = kLivoxCmdParameterConfig;
  const Bytes data = EncodeLivoxKeyValues({MakeLivoxHostValue(kLivoxKeyPointDataHost, "192.168.1.50", 56301, 56300),
                                           MakeLivoxHostValue(kLivoxKeyImuDataHost, "192.168.1.50", 56401, 56400)});
  // crc16 0xA1E1, crc32 0xC146C799 (python3, see the file comment).
  EXPECT_EQ(EncodeLivoxCommand(h, data),
            FromHex("aa0034007856341200010000000000000000e1a199c746c10200000006000800c0a80132eddbecdb07000800c0a80132"
                    "51dc50dc"));
  LivoxCommandView v;
  const Bytes frame = EncodeLivoxCommand(h, data);
  ASSERT_EQ(DecodeLivoxCommand(frame.data(), frame.size(), &v), LivoxCommandError::kNone);
  EXPECT_EQ(v.header.seq_num, 0x12345678u);
  EXPECT_EQ(v.header.cmd_id, kLivoxCmdParameterConfig);
  std::vector<LivoxKeyValue> entries;
  std::string why;
  ASSERT_TRUE(DecodeLivoxKeyValues(v.data, v.data_size, &entries, &why)) << why;
  ASSERT_EQ(entries.size(), 2u);
  std::string ip;
  int host_port = 0, lidar_port = 0;
  ASSERT_TRUE(ParseLivoxHostValue(entries[1], &ip, &host_port, &lidar_port));
  EXPECT_EQ(entries[1].key, kLivoxKeyImuDataHost);
  EXPECT_EQ(ip, "192.168.1.50");
  EXPECT_EQ(host_port, 56401);
  EXPECT_EQ(lidar_port, 56400);
}

TEST(LivoxControlCodecTest, DiscoveryAckKnownAnswerAndRoundTrip) {
  LivoxDeviceInfo info;
  info.serial = "47MDL1234567890";
  info.ip = "192.168.1.3";
  info.command_port = 56100;
  LivoxCommandHeader h;
  h.seq_num = 7;
  h.cmd_type = kLivoxCmdTypeAck;
  h.sender_type = kLivoxSenderLidar;
  // crc16 0xBCED, crc32 0x413C5A3E.
  const Bytes frame = EncodeLivoxCommand(h, EncodeLivoxDiscoveryAck(info));
  EXPECT_EQ(frame, FromHex("aa0030000700000000000101000000000000edbc3e5a3c41000934374d444c3132333435363738393000c0a80103"
                           "24db"));
  LivoxCommandView v;
  ASSERT_EQ(DecodeLivoxCommand(frame.data(), frame.size(), &v), LivoxCommandError::kNone);
  LivoxDeviceInfo back;
  std::string why;
  ASSERT_TRUE(DecodeLivoxDiscoveryAck(v.data, v.data_size, &back, &why)) << why;
  EXPECT_EQ(back.device_type, kLivoxDeviceTypeMid360);
  EXPECT_EQ(back.serial, info.serial);
  EXPECT_EQ(back.ip, info.ip);
  EXPECT_EQ(back.command_port, 56100);
  EXPECT_FALSE(DecodeLivoxDiscoveryAck(v.data, v.data_size - 1, &back, &why));
  EXPECT_NE(why.find("24 data bytes"), std::string::npos) << why;
}

TEST(LivoxControlCodecTest, BadFramesAreRejectedByReason) {
  LivoxCommandHeader h;
  h.cmd_id = kLivoxCmdParameterConfig;
  const Bytes good = EncodeLivoxCommand(h, EncodeLivoxKeyValues({MakeLivoxWorkModeValue(kLivoxWorkModeSampling)}));
  LivoxCommandView v;
  auto decode = [&](const Bytes& b) { return DecodeLivoxCommand(b.data(), b.size(), &v); };
  EXPECT_EQ(decode(Bytes(good.begin(), good.begin() + 23)), LivoxCommandError::kTooShort);
  Bytes b = good;
  b[0] = 0xAB;
  EXPECT_EQ(decode(b), LivoxCommandError::kBadSof);
  b = good;
  b[1] = 1;
  EXPECT_EQ(decode(b), LivoxCommandError::kBadVersion);
  EXPECT_EQ(decode(Bytes(good.begin(), good.end() - 1)), LivoxCommandError::kTruncated);
  b = good;
  b.push_back(0);
  EXPECT_EQ(decode(b), LivoxCommandError::kLengthMismatch);
  b = good;
  b[8] ^= 1;  // the cmd_id, under the crc16
  EXPECT_EQ(decode(b), LivoxCommandError::kBadHeaderCrc);
  b = good;
  b.back() ^= 1;  // the data, under the crc32
  EXPECT_EQ(decode(b), LivoxCommandError::kBadDataCrc);
  b = good;
  b[14] = 0x55;  // reserved: neither crc's
  EXPECT_EQ(decode(b), LivoxCommandError::kBadHeaderCrc);
  EXPECT_STREQ(LivoxCommandErrorName(LivoxCommandError::kBadDataCrc), "bad_data_crc");
  std::uint8_t small[30];
  EXPECT_MESSAGE(EncodeLivoxCommand(h, good.data(), 10, small, sizeof(small)), "does not fit the buffer of 30 bytes");
}

TEST(LivoxControlCodecTest, MalformedKeyValueListsSayWhatIsWrong) {
  std::vector<LivoxKeyValue> entries;
  std::string why;
  const Bytes good = EncodeLivoxKeyValues({MakeLivoxWorkModeValue(kLivoxWorkModeIdle), {0x0014, {0}}});
  EXPECT_TRUE(DecodeLivoxKeyValues(good.data(), good.size(), &entries, &why));
  EXPECT_FALSE(DecodeLivoxKeyValues(good.data(), 3, &entries, &why));
  EXPECT_NE(why.find("key_num"), std::string::npos) << why;
  EXPECT_FALSE(DecodeLivoxKeyValues(good.data(), good.size() - 1, &entries, &why));
  EXPECT_NE(why.find("entry 1 (key 0x0014) claims 1 value bytes, 0 remain"), std::string::npos) << why;
  Bytes longer = good;
  longer.push_back(9);
  EXPECT_FALSE(DecodeLivoxKeyValues(longer.data(), longer.size(), &entries, &why));
  EXPECT_NE(why.find("1 bytes follow the last of 2 entries"), std::string::npos) << why;
  EXPECT_MESSAGE(MakeLivoxHostValue(kLivoxKeyPointDataHost, "::1", 56301, 56300), "ip must be a dotted IPv4 address, got '::1'");
  std::array<std::uint8_t, 4> ip{};
  EXPECT_FALSE(ParseIpv4("256.1.1.1", &ip));
  EXPECT_FALSE(ParseIpv4("1.2.3", &ip));
  EXPECT_FALSE(ParseIpv4("1.2.3.4 ", &ip));
  EXPECT_TRUE(ParseIpv4("10.0.0.255", &ip));
  EXPECT_EQ(ip[3], 255);
}

TEST(LivoxControlClientTest, ParametersAreCheckedByName) {
  LivoxControlClientParams p;
  p.host_address = "127.0.0.1";
  EXPECT_NO_THROW(p.Validate());
  auto bad = [&](auto change, const char* message) {
    LivoxControlClientParams q = p;
    change(&q);
    EXPECT_MESSAGE(q.Validate(), message);
  };
  bad([](auto* q) { q->host_address = "0.0.0.0"; }, "host_address must be this host's dotted IPv4 address");
  bad([](auto* q) { q->discovery_address = "localhost"; }, "discovery_address must be a dotted IPv4 address");
  bad([](auto* q) { q->point_port = 0; }, "point_port must be in 1..65535, got 0");
  bad([](auto* q) { q->command_bind_port = 70000; }, "command_bind_port must be in 0..65535");
  bad([](auto* q) { q->timeout_s = 0.0; }, "timeout_s must be in (0, 60]");
  bad([](auto* q) { q->attempts = 0; }, "attempts must be in 1..100, got 0");
  bad([](auto* q) { q->serial = std::string(17, 'x'); }, "serial must have at most 16 characters");
  LivoxSensorControlParams s;
  s.bind_address = "0.0.0.0";
  EXPECT_MESSAGE(s.Validate(), "reported_ip must be a unicast dotted IPv4 address");
}

// The emulated sensor polled on its own thread (bounded: at most 20 s) while the client waits.
class SensorThread {
 public:
  explicit SensorThread(LivoxSensorControl* sensor) : sensor_(sensor), thread_([this] { Loop(); }) {}
  ~SensorThread() {
    stop_ = true;
    thread_.join();
  }

 private:
  void Loop() {
    const auto t0 = std::chrono::steady_clock::now();
    while (!stop_ && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
      sensor_->Poll();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  LivoxSensorControl* sensor_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

LivoxSensorControlParams LoopbackSensor() {
  LivoxSensorControlParams s;
  s.discovery_port = 0;
  s.command_port = 0;
  s.serial = "TESTMID360000001";
  return s;
}

LivoxControlClientParams ClientFor(const LivoxSensorControl& sensor) {
  LivoxControlClientParams c;
  c.discovery_address = "127.0.0.1";
  c.discovery_port = sensor.discovery_port();
  c.bind_address = "127.0.0.1";
  c.discovery_bind_port = 0;
  c.command_bind_port = 0;
  c.host_address = "127.0.0.1";
  c.point_port = 40001;
  c.imu_port = 40002;
  c.timeout_s = 0.5;
  return c;
}

TEST(LivoxControlClientTest, DiscoversAndConfiguresTheEmulatedSensorOnLoopback) {
  LivoxSensorControl sensor(LoopbackSensor(), LivoxStreamConfig{});
  EXPECT_FALSE(sensor.sampling_gate()->open);  // idle until a host sets the work mode
  LivoxControlResult r;
  {
    SensorThread thread(&sensor);
    LivoxControlClient client(ClientFor(sensor));
    r = client.Run();
  }
  EXPECT_EQ(r.device.serial, "TESTMID360000001");
  EXPECT_EQ(r.device.ip, "127.0.0.1");
  EXPECT_EQ(r.device.device_type, kLivoxDeviceTypeMid360);
  EXPECT_EQ(r.device.command_port, sensor.command_port());
  EXPECT_GE(r.discovery_attempts, 1);
  EXPECT_GE(r.config_attempts, 2);
  const LivoxStreamConfig& s = sensor.stream();
  EXPECT_EQ(s.point_host, "127.0.0.1");
  EXPECT_EQ(s.point_port, 40001);
  EXPECT_EQ(s.imu_port, 40002);
  EXPECT_EQ(s.work_mode, kLivoxWorkModeSampling);
  EXPECT_TRUE(sensor.sampling_gate()->open);
  EXPECT_EQ(sensor.version(), 2u);  // the hosts, then the mode
  EXPECT_GE(sensor.stats().discoveries, 1u);
  EXPECT_GE(sensor.stats().configurations, 2u);
  EXPECT_EQ(sensor.stats().refused, 0u);
}

TEST(LivoxControlClientTest, ARefusedSettingThrowsWithTheKeyAndTheCode) {
  LivoxSensorControl sensor(LoopbackSensor(), LivoxStreamConfig{});
  SensorThread thread(&sensor);
  LivoxControlClient client(ClientFor(sensor));
  const LivoxDeviceInfo device = client.Discover();
  client.SetWorkMode(device, kLivoxWorkModeSampling);
  EXPECT_TRUE(sensor.sampling_gate()->open);
  EXPECT_MESSAGE(client.SetWorkMode(device, 0x07), "refused the parameter configuration: ret_code 0x03, key 0x001A");
  EXPECT_TRUE(sensor.sampling_gate()->open);  // the refused mode changed nothing
  client.SetWorkMode(device, kLivoxWorkModeIdle);
  EXPECT_FALSE(sensor.sampling_gate()->open);
}

TEST(LivoxControlClientTest, NoSensorIsAClearErrorNamingTheAddress) {
  // A bound socket that never answers stands for the absent sensor.
  UdpTransportParams silent;
  const UdpTransport nobody(silent);
  LivoxControlClientParams c;
  c.discovery_address = "127.0.0.1";
  c.discovery_port = nobody.local_port();
  c.bind_address = "127.0.0.1";
  c.discovery_bind_port = 0;
  c.command_bind_port = 0;
  c.host_address = "127.0.0.1";
  c.timeout_s = 0.05;
  c.attempts = 3;
  LivoxControlClient client(c);
  const std::string expected = "no Livox sensor answered the discovery 0x0000 at 127.0.0.1:" +
                               std::to_string(nobody.local_port()) + " (3 attempts, 0.05 s each";
  EXPECT_MESSAGE(client.Run(), expected.c_str());
  EXPECT_EQ(client.result().discovery_attempts, 3);
}

TEST(LivoxControlClientTest, OnlyTheAskedSerialIsTaken) {
  LivoxSensorControl sensor(LoopbackSensor(), LivoxStreamConfig{});
  SensorThread thread(&sensor);
  LivoxControlClientParams c = ClientFor(sensor);
  c.serial = "SOMEOTHERSENSOR";
  c.timeout_s = 0.05;
  c.attempts = 2;
  LivoxControlClient client(c);
  EXPECT_MESSAGE(client.Discover(), "serial 'SOMEOTHERSENSOR'");
  EXPECT_GE(client.result().ignored, 1u);  // the sensor did answer, with its own serial
}

}  // namespace
}  // namespace spinner::systems::hardware
