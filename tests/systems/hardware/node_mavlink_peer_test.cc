// The independent-peer test: the npm package node-mavlink (2.3.0, installed by the
// ctest fixture hardware_node_mavlink_install) decodes the frames our MavlinkEncoder writes,
// and our MavlinkParser decodes the frames node-mavlink writes, field for field.
//
// The peer is tests/systems/hardware/peer/peer.js (see its header for the JSON it prints).
// Floats are compared bit for bit (NaN only as "is NaN": node-mavlink does not expose NaN
// payload bits), since both sides do IEEE float32 round trips; arrays element by element.
// Two documented differences of node-mavlink are checked as such: an all-zero payload goes
// out with len 0 (we keep one byte, as the reference C library does), and it does not know
// ESC_STATUS (291, work in progress in common.xml), so it drops such frames as unknown.
// Signing is checked both ways too: node-mavlink's MavLinkPacketSignature verifies the
// signatures we write (and rejects tampered ones), and our parser verifies the frames
// node-mavlink signs, which our encoder reproduces byte for byte.
//
// Node, npm and the package are required: if any is missing these tests fail, they do not skip.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "spinner/systems/hardware/mavlink_crc.h"
#include "spinner/systems/hardware/mavlink_frame.h"
#include "spinner/systems/hardware/mavlink_messages.h"
#include "tests/test_utilities/hex.h"

namespace spinner::systems::hardware {
namespace {

using ::spinner::testing::Hex;
using ::spinner::testing::FromHex;

using Bytes = std::vector<std::uint8_t>;
using nlohmann::json;

// ---------------------------------------------------------------------------------------------
// Running the peer.

struct PeerRun {
  int exit_status = -1;  // -1: did not exit normally
  std::string output;    // stdout (stderr goes to the test's stderr)
};

std::string Quoted(const std::string& s) { return "'" + s + "'"; }

// Runs `node peer.js <mode>`, with `input` (if any) on stdin through a temporary file.
PeerRun RunPeer(const std::string& mode, const std::string& input = "") {
  std::string input_path;
  if (!input.empty()) {
    std::string pattern = ::testing::TempDir() + "spinner_mavlink_peer_XXXXXX";
    std::vector<char> name(pattern.begin(), pattern.end());
    name.push_back('\0');
    int fd = mkstemp(name.data());
    if (fd < 0) return {};
    input_path = name.data();
    std::FILE* file = fdopen(fd, "w");
    std::fwrite(input.data(), 1, input.size(), file);
    std::fclose(file);
  }
  std::string command = "NODE_PATH=" + Quoted(SPINNER_NODE_PEER_MODULES) + " " +
                        Quoted(SPINNER_NODE_EXECUTABLE) + " " + Quoted(SPINNER_MAVLINK_PEER_JS) +
                        " " + mode;
  if (!input_path.empty()) command += " < " + Quoted(input_path);
  PeerRun run;
  if (std::FILE* pipe = popen(command.c_str(), "r")) {
    char buffer[4096];
    std::size_t n;
    while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) run.output.append(buffer, n);
    int status = pclose(pipe);
    if (status != -1 && WIFEXITED(status)) run.exit_status = WEXITSTATUS(status);
  }
  if (!input_path.empty()) std::remove(input_path.c_str());
  return run;
}

std::string PeerFailure(const std::string& mode, const PeerRun& run) {
  return "`node peer.js " + mode + "` exited with status " + std::to_string(run.exit_status) +
         " (node: " SPINNER_NODE_EXECUTABLE ", node_modules: " SPINNER_NODE_PEER_MODULES
         "; node and the npm package node-mavlink are required: run the ctest fixture "
         "hardware_node_mavlink_install, and scripts/run to install node and npm)";
}

std::vector<json> JsonLines(const std::string& text) {
  std::vector<json> lines;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty()) lines.push_back(json::parse(line));
    start = end + 1;
  }
  return lines;
}

// ---------------------------------------------------------------------------------------------
// Fields, as our structs hold them, and their comparison with the peer's JSON.

struct Field {
  std::string name;
  char kind = 'u';  // 'u' unsigned, 's' signed, 'f' float
  bool array = false;
  std::vector<std::uint64_t> u;
  std::vector<std::int64_t> s;
  std::vector<float> f;
};

class Fields {
 public:
  template <typename T>
  Fields& Add(const char* name, T value) {
    Field field{name, Kind<T>(), false, {}, {}, {}};
    Push(&field, value);
    fields_.push_back(field);
    return *this;
  }
  template <typename T, std::size_t N>
  Fields& Add(const char* name, const std::array<T, N>& values) {
    Field field{name, Kind<T>(), true, {}, {}, {}};
    for (T v : values) Push(&field, v);
    fields_.push_back(field);
    return *this;
  }
  const std::vector<Field>& fields() const { return fields_; }

 private:
  template <typename T>
  static char Kind() {
    if (std::is_floating_point_v<T>) return 'f';
    return std::is_signed_v<T> ? 's' : 'u';
  }
  template <typename T>
  static void Push(Field* field, T value) {
    if constexpr (std::is_floating_point_v<T>) {
      field->f.push_back(value);
    } else if constexpr (std::is_signed_v<T>) {
      field->s.push_back(value);
    } else {
      field->u.push_back(value);
    }
  }
  std::vector<Field> fields_;
};

std::vector<Field> FieldsOf(const Heartbeat& m) {
  return Fields()
      .Add("custom_mode", m.custom_mode)
      .Add("type", m.type)
      .Add("autopilot", m.autopilot)
      .Add("base_mode", m.base_mode)
      .Add("system_status", m.system_status)
      .Add("mavlink_version", m.mavlink_version)
      .fields();
}
std::vector<Field> FieldsOf(const Attitude& m) {
  return Fields()
      .Add("time_boot_ms", m.time_boot_ms)
      .Add("roll", m.roll)
      .Add("pitch", m.pitch)
      .Add("yaw", m.yaw)
      .Add("rollspeed", m.rollspeed)
      .Add("pitchspeed", m.pitchspeed)
      .Add("yawspeed", m.yawspeed)
      .fields();
}
std::vector<Field> FieldsOf(const HighresImu& m) {
  return Fields()
      .Add("time_usec", m.time_usec)
      .Add("xacc", m.xacc)
      .Add("yacc", m.yacc)
      .Add("zacc", m.zacc)
      .Add("xgyro", m.xgyro)
      .Add("ygyro", m.ygyro)
      .Add("zgyro", m.zgyro)
      .Add("xmag", m.xmag)
      .Add("ymag", m.ymag)
      .Add("zmag", m.zmag)
      .Add("abs_pressure", m.abs_pressure)
      .Add("diff_pressure", m.diff_pressure)
      .Add("pressure_alt", m.pressure_alt)
      .Add("temperature", m.temperature)
      .Add("fields_updated", m.fields_updated)
      .Add("id", m.id)
      .fields();
}
std::vector<Field> FieldsOf(const SetActuatorControlTarget& m) {
  return Fields()
      .Add("time_usec", m.time_usec)
      .Add("controls", m.controls)
      .Add("group_mlx", m.group_mlx)
      .Add("target_system", m.target_system)
      .Add("target_component", m.target_component)
      .fields();
}
std::vector<Field> FieldsOf(const Odometry& m) {
  return Fields()
      .Add("time_usec", m.time_usec)
      .Add("x", m.x)
      .Add("y", m.y)
      .Add("z", m.z)
      .Add("q", m.q)
      .Add("vx", m.vx)
      .Add("vy", m.vy)
      .Add("vz", m.vz)
      .Add("rollspeed", m.rollspeed)
      .Add("pitchspeed", m.pitchspeed)
      .Add("yawspeed", m.yawspeed)
      .Add("pose_covariance", m.pose_covariance)
      .Add("velocity_covariance", m.velocity_covariance)
      .Add("frame_id", m.frame_id)
      .Add("child_frame_id", m.child_frame_id)
      .Add("reset_counter", m.reset_counter)
      .Add("estimator_type", m.estimator_type)
      .Add("quality", m.quality)
      .fields();
}

std::vector<Field> FieldsOf(const EscStatus& m) {
  return Fields()
      .Add("time_usec", m.time_usec)
      .Add("rpm", m.rpm)
      .Add("voltage", m.voltage)
      .Add("current", m.current)
      .Add("index", m.index)
      .fields();
}

// Our decoding of a frame of one of the messages node-mavlink knows; false for others.
bool DecodeFields(const MavlinkFrame& frame, std::vector<Field>* fields) {
  Heartbeat heartbeat;
  Attitude attitude;
  HighresImu imu;
  SetActuatorControlTarget actuators;
  Odometry odometry;
  if (Decode(frame, &heartbeat)) *fields = FieldsOf(heartbeat);
  else if (Decode(frame, &attitude)) *fields = FieldsOf(attitude);
  else if (Decode(frame, &imu)) *fields = FieldsOf(imu);
  else if (Decode(frame, &actuators)) *fields = FieldsOf(actuators);
  else if (Decode(frame, &odometry)) *fields = FieldsOf(odometry);
  else return false;
  return true;
}

std::uint32_t Bits(float v) {
  std::uint32_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

bool SameFloat(float a, float b) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  return Bits(a) == Bits(b);
}

// The peer's value of a float field: a number that must be a float32 exactly, or one of the
// strings "-0", "NaN", "Infinity", "-Infinity".
::testing::AssertionResult JsonFloat(const json& v, float* out) {
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "-0") *out = -0.0f;
    else if (s == "NaN") *out = std::numeric_limits<float>::quiet_NaN();
    else if (s == "Infinity") *out = std::numeric_limits<float>::infinity();
    else if (s == "-Infinity") *out = -std::numeric_limits<float>::infinity();
    else return ::testing::AssertionFailure() << "not a float: " << v.dump();
    return ::testing::AssertionSuccess();
  }
  if (!v.is_number()) return ::testing::AssertionFailure() << "not a float: " << v.dump();
  const double d = v.get<double>();
  *out = static_cast<float>(d);
  if (static_cast<double>(*out) != d) {
    return ::testing::AssertionFailure() << v.dump() << " is not a float32 value";
  }
  return ::testing::AssertionSuccess();
}

// 64-bit integers come as decimal strings, the others as numbers.
::testing::AssertionResult JsonInteger(const json& v, char kind, std::uint64_t* u, std::int64_t* s) {
  try {
    if (v.is_string()) {
      if (kind == 'u') *u = std::stoull(v.get<std::string>());
      else *s = std::stoll(v.get<std::string>());
    } else if (v.is_number_integer()) {
      if (kind == 'u') *u = v.get<std::uint64_t>();
      else *s = v.get<std::int64_t>();
    } else {
      return ::testing::AssertionFailure() << "not an integer: " << v.dump();
    }
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "not an integer: " << v.dump() << " (" << e.what() << ")";
  }
  return ::testing::AssertionSuccess();
}

std::string FloatText(float v) {
  char text[64];
  std::snprintf(text, sizeof text, "%.9g (bits 0x%08x)", static_cast<double>(v), Bits(v));
  return text;
}

// Compares our fields with the peer's {"name": value} object, every field and no others.
void ExpectSameFields(const std::vector<Field>& ours, const json& theirs, const std::string& where) {
  ASSERT_TRUE(theirs.is_object()) << where << ": " << theirs.dump();
  EXPECT_EQ(theirs.size(), ours.size()) << where << ": field count; node-mavlink: " << theirs.dump();
  for (const Field& field : ours) {
    const std::string at = where + ", field " + field.name;
    if (!theirs.contains(field.name)) {
      ADD_FAILURE() << at << ": missing on node-mavlink's side";
      continue;
    }
    const json& value = theirs[field.name];
    const std::size_t count = field.kind == 'f' ? field.f.size()
                              : field.kind == 's' ? field.s.size() : field.u.size();
    std::vector<json> elements;
    if (field.array) {
      if (!value.is_array() || value.size() != count) {
        ADD_FAILURE() << at << ": expected an array of " << count << ", node-mavlink: " << value.dump();
        continue;
      }
      for (const json& e : value) elements.push_back(e);
    } else {
      elements.push_back(value);
    }
    for (std::size_t i = 0; i < count; ++i) {
      const std::string element = field.array ? at + "[" + std::to_string(i) + "]" : at;
      if (field.kind == 'f') {
        float theirs_value = 0;
        auto ok = JsonFloat(elements[i], &theirs_value);
        if (!ok) {
          ADD_FAILURE() << element << ": " << ok.message();
        } else if (!SameFloat(field.f[i], theirs_value)) {
          ADD_FAILURE() << element << ": ours " << FloatText(field.f[i]) << ", node-mavlink "
                        << FloatText(theirs_value);
        }
      } else {
        std::uint64_t u = 0;
        std::int64_t s = 0;
        auto ok = JsonInteger(elements[i], field.kind, &u, &s);
        if (!ok) ADD_FAILURE() << element << ": " << ok.message();
        else if (field.kind == 'u') EXPECT_EQ(field.u[i], u) << element;
        else EXPECT_EQ(field.s[i], s) << element;
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// Random messages (fixed seed). Each field is zero with probability 1/4, so that trailing-zero
// trimming (and the receivers' zero-fill) is exercised at many lengths; floats are otherwise
// any bit pattern: normal, subnormal, -0, infinities and NaN all occur.

class RandomMessages {
 public:
  explicit RandomMessages(std::uint64_t seed) : rng_(seed) {}

  template <typename T>
  T Int() {
    if (Zero()) return 0;
    return static_cast<T>(rng_());
  }
  float Float() {
    if (Zero()) return 0.0f;
    std::uint32_t bits = static_cast<std::uint32_t>(rng_());
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  template <std::size_t N>
  std::array<float, N> Floats() {
    std::array<float, N> a{};
    if (Zero()) return a;  // also whole zero arrays
    for (float& v : a) v = Float();
    return a;
  }

  Heartbeat MakeHeartbeat() {
    Heartbeat m;
    m.custom_mode = Int<std::uint32_t>();
    m.type = Int<std::uint8_t>();
    m.autopilot = Int<std::uint8_t>();
    m.base_mode = Int<std::uint8_t>();
    m.system_status = Int<std::uint8_t>();
    m.mavlink_version = Int<std::uint8_t>();
    return m;
  }
  Attitude MakeAttitude() {
    Attitude m;
    m.time_boot_ms = Int<std::uint32_t>();
    m.roll = Float();
    m.pitch = Float();
    m.yaw = Float();
    m.rollspeed = Float();
    m.pitchspeed = Float();
    m.yawspeed = Float();
    return m;
  }
  HighresImu MakeHighresImu() {
    HighresImu m;
    m.time_usec = Int<std::uint64_t>();
    for (float* v : {&m.xacc, &m.yacc, &m.zacc, &m.xgyro, &m.ygyro, &m.zgyro, &m.xmag, &m.ymag,
                     &m.zmag, &m.abs_pressure, &m.diff_pressure, &m.pressure_alt, &m.temperature}) {
      *v = Float();
    }
    m.fields_updated = Int<std::uint16_t>();
    m.id = Int<std::uint8_t>();
    return m;
  }
  SetActuatorControlTarget MakeSetActuatorControlTarget() {
    SetActuatorControlTarget m;
    m.time_usec = Int<std::uint64_t>();
    m.controls = Floats<8>();
    m.group_mlx = Int<std::uint8_t>();
    m.target_system = Int<std::uint8_t>();
    m.target_component = Int<std::uint8_t>();
    return m;
  }
  Odometry MakeOdometry() {
    Odometry m;
    m.time_usec = Int<std::uint64_t>();
    for (float* v : {&m.x, &m.y, &m.z, &m.vx, &m.vy, &m.vz, &m.rollspeed, &m.pitchspeed,
                     &m.yawspeed}) {
      *v = Float();
    }
    m.q = Floats<4>();
    m.pose_covariance = Floats<21>();
    m.velocity_covariance = Floats<21>();
    m.frame_id = Int<std::uint8_t>();
    m.child_frame_id = Int<std::uint8_t>();
    m.reset_counter = Int<std::uint8_t>();
    m.estimator_type = Int<std::uint8_t>();
    m.quality = Int<std::int8_t>();
    return m;
  }
  EscStatus MakeEscStatus() {
    EscStatus m;
    m.time_usec = Int<std::uint64_t>();
    for (auto& v : m.rpm) v = Int<std::int32_t>();
    m.voltage = Floats<4>();
    m.current = Floats<4>();
    m.index = Int<std::uint8_t>();
    return m;
  }
  std::uint8_t Byte() { return static_cast<std::uint8_t>(rng_()); }

 private:
  bool Zero() { return rng_() % 4 == 0; }
  std::mt19937_64 rng_;
};

// A frame we wrote, and what node-mavlink should make of it.
struct Sent {
  Bytes frame;
  std::uint32_t message_id = 0;
  std::string name;
  std::vector<Field> fields;
};

template <typename M>
Sent EncodeWith(RandomMessages* random, const M& message) {
  MavlinkEncoder encoder(random->Byte(), random->Byte());
  encoder.set_sequence(random->Byte());
  Sent sent;
  sent.frame.resize(kMavlinkMaxFrameLength);
  sent.frame.resize(encoder.Encode(message, sent.frame.data()));
  sent.message_id = M::kMessageId;
  sent.name = FindMavlinkMessageInfo(M::kMessageId)->name;
  sent.fields = FieldsOf(message);
  return sent;
}

constexpr int kRandomFramesPerMessage = 200;

// ---------------------------------------------------------------------------------------------

TEST(NodeMavlinkPeer, PeerIsNodeMavlink230) {
  PeerRun run = RunPeer("version");
  ASSERT_EQ(run.exit_status, 0) << PeerFailure("version", run);
  EXPECT_EQ(run.output, "2.3.0\n");
}

// Our frames, read by node-mavlink's MavLinkPacketSplitter + MavLinkPacketParser as one stream.
TEST(NodeMavlinkPeer, NodeMavlinkDecodesOurFramesFieldForField) {
  RandomMessages random(20240808);
  std::vector<Sent> sent;
  // Every message both sides know, all zero first (we send len 1, one zero byte), then random.
  sent.push_back(EncodeWith(&random, [] {
    Heartbeat m;
    m.mavlink_version = 0;
    return m;
  }()));
  sent.push_back(EncodeWith(&random, Attitude{}));
  sent.push_back(EncodeWith(&random, HighresImu{}));
  sent.push_back(EncodeWith(&random, SetActuatorControlTarget{}));
  sent.push_back(EncodeWith(&random, Odometry{}));
  for (const Sent& s : sent) ASSERT_EQ(s.frame[1], 1) << s.name << ": all zero goes out with len 1";
  for (int i = 0; i < kRandomFramesPerMessage; ++i) {
    sent.push_back(EncodeWith(&random, random.MakeHeartbeat()));
    sent.push_back(EncodeWith(&random, random.MakeAttitude()));
    sent.push_back(EncodeWith(&random, random.MakeHighresImu()));
    sent.push_back(EncodeWith(&random, random.MakeSetActuatorControlTarget()));
    sent.push_back(EncodeWith(&random, random.MakeOdometry()));
  }

  // ESC_STATUS frames go into the stream too: node-mavlink does not know id 291 and must skip
  // each one whole (counted as unknown), losing none of the frames around it.
  std::string input;
  int esc_frames = 0;
  for (std::size_t i = 0; i < sent.size(); ++i) {
    input += Hex(sent[i].frame) + "\n";
    if (i % 97 == 50) {
      Sent esc = EncodeWith(&random, random.MakeEscStatus());
      input += Hex(esc.frame) + "\n";
      ++esc_frames;
    }
  }
  ASSERT_GT(esc_frames, 0);

  PeerRun run = RunPeer("decode", input);
  ASSERT_EQ(run.exit_status, 0) << PeerFailure("decode", run);
  std::vector<json> lines = JsonLines(run.output);
  ASSERT_EQ(lines.size(), sent.size() + 1) << "one line per known frame and a summary";
  const json& summary = lines.back().at("summary");
  EXPECT_EQ(summary.at("valid").get<std::size_t>(), sent.size());
  EXPECT_EQ(summary.at("invalid").get<int>(), 0) << "node-mavlink rejected checksums of ours";
  EXPECT_EQ(summary.at("unknown").get<int>(), esc_frames) << "ESC_STATUS frames";

  std::map<std::uint32_t, int> trimmed;  // frames with 1 < len < max, per message
  for (std::size_t i = 0; i < sent.size(); ++i) {
    const Sent& s = sent[i];
    const json& got = lines[i];
    const std::string where = "frame " + std::to_string(i) + " (" + s.name + ", " + Hex(s.frame) + ")";
    ASSERT_EQ(got.at("msgid").get<std::uint32_t>(), s.message_id) << where;
    EXPECT_EQ(got.at("name").get<std::string>(), s.name) << where;
    EXPECT_EQ(got.at("len").get<int>(), s.frame[1]) << where;
    EXPECT_EQ(got.at("incompat").get<int>(), s.frame[2]) << where;
    EXPECT_EQ(got.at("compat").get<int>(), s.frame[3]) << where;
    EXPECT_EQ(got.at("seq").get<int>(), s.frame[4]) << where;
    EXPECT_EQ(got.at("sysid").get<int>(), s.frame[5]) << where;
    EXPECT_EQ(got.at("compid").get<int>(), s.frame[6]) << where;
    const std::size_t crc_at = kMavlinkHeaderLength + s.frame[1];
    EXPECT_EQ(got.at("crc").get<int>(), s.frame[crc_at] | s.frame[crc_at + 1] << 8) << where;
    ExpectSameFields(s.fields, got.at("fields"), where);
    const int max_length = FindMavlinkMessageInfo(s.message_id)->max_length;
    if (s.frame[1] > 1 && s.frame[1] < max_length) ++trimmed[s.message_id];
    if (::testing::Test::HasFailure()) break;  // the first broken frame is enough
  }
  // Trimming (and node-mavlink's zero-fill) is exercised for every message.
  for (std::uint32_t id : {0u, 30u, 105u, 139u, 331u}) {
    if (::testing::Test::HasFailure()) break;  // (the loop above stopped early)
    EXPECT_GT(trimmed[id], 10) << FindMavlinkMessageInfo(id)->name << ": trimmed frames";
  }
}

// node-mavlink's frames (MavLinkProtocolV2.serialize), read by our MavlinkParser as one stream.
TEST(NodeMavlinkPeer, CodecDecodesNodeMavlinkFramesFieldForField) {
  PeerRun run = RunPeer("encode");
  ASSERT_EQ(run.exit_status, 0) << PeerFailure("encode", run);
  std::vector<json> lines = JsonLines(run.output);
  const std::vector<std::string> expected_names = {
      "HEARTBEAT",   "HEARTBEAT",   "ATTITUDE",  "HIGHRES_IMU", "HIGHRES_IMU",
      "SET_ACTUATOR_CONTROL_TARGET", "ODOMETRY", "ODOMETRY"};
  ASSERT_EQ(lines.size(), expected_names.size()) << run.output;

  Bytes stream;
  std::vector<Bytes> frames;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    EXPECT_EQ(lines[i].at("name").get<std::string>(), expected_names[i]);
    frames.push_back(FromHex(lines[i].at("hex").get<std::string>()));
    stream.insert(stream.end(), frames.back().begin(), frames.back().end());
  }
  // The ATTITUDE test vector of mavlink_test.cc (AttitudeTestVector), as node-mavlink writes it.
  EXPECT_EQ(lines[2].at("hex").get<std::string>(),
            "fd1c00000101011e0000d2040000cdcccc3dcdcc4cbe9a99993e0000803f0000004000004040633a");

  MavlinkParser parser;
  std::vector<MavlinkFrame> decoded;
  parser.Feed(stream.data(), stream.size(), [&](const MavlinkFrame& f) { decoded.push_back(f); });
  const MavlinkParserStats& stats = parser.stats();
  EXPECT_EQ(stats.skipped_bytes, 0u);
  EXPECT_EQ(stats.bad_crc, 0u);
  EXPECT_EQ(stats.truncated, 0u);
  EXPECT_EQ(stats.bad_length, 0u);
  EXPECT_EQ(stats.unknown_message_id, 0u);
  ASSERT_EQ(decoded.size(), lines.size());

  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json& line = lines[i];
    const MavlinkFrame& frame = decoded[i];
    const std::string where = "frame " + std::to_string(i) + " (" + expected_names[i] + ", " +
                              line.at("hex").get<std::string>() + ")";
    EXPECT_EQ(frame.message_id, line.at("msgid").get<std::uint32_t>()) << where;
    EXPECT_STREQ(FindMavlinkMessageInfo(frame.message_id)->name, expected_names[i].c_str()) << where;
    EXPECT_EQ(frame.system_id, line.at("sysid").get<int>()) << where;
    EXPECT_EQ(frame.component_id, line.at("compid").get<int>()) << where;
    EXPECT_EQ(frame.sequence, line.at("seq").get<int>()) << where;
    EXPECT_EQ(frame.payload_length, frames[i][1]) << where;
    EXPECT_FALSE(frame.is_signed) << where;
    std::vector<Field> fields;
    ASSERT_TRUE(DecodeFields(frame, &fields)) << where;
    ExpectSameFields(fields, line.at("fields"), where);

    // Re-encoded by us, the frame is node-mavlink's byte for byte, except that an all-zero
    // payload goes out with len 1 (one zero byte) where node-mavlink sends len 0.
    const MavlinkMessageInfo* info = FindMavlinkMessageInfo(frame.message_id);
    MavlinkEncoder encoder(frame.system_id, frame.component_id);
    encoder.set_sequence(frame.sequence);
    Bytes ours(kMavlinkMaxFrameLength);
    ours.resize(encoder.EncodePayload(frame.message_id, info->crc_extra, frame.payload.data(),
                                      info->max_length, ours.data()));
    if (frame.payload_length == 0) {
      ASSERT_EQ(ours.size(), kMavlinkHeaderLength + 1 + kMavlinkChecksumLength) << where;
      EXPECT_EQ(ours[1], 1) << where;
      EXPECT_EQ(ours[kMavlinkHeaderLength], 0) << where;
    } else {
      EXPECT_EQ(Hex(ours), line.at("hex").get<std::string>()) << where;
    }
  }

  // The all-zero HEARTBEAT: len 0 on the wire, all zeros after our zero-fill (mavlink_version
  // too, whose struct default is 3).
  ASSERT_EQ(frames[0].size(), kMavlinkHeaderLength + kMavlinkChecksumLength);
  EXPECT_EQ(frames[0][1], 0) << "node-mavlink sends an all-zero payload with len 0";
  EXPECT_EQ(decoded[0].payload_length, 0);
  Heartbeat zero;
  ASSERT_TRUE(Decode(decoded[0], &zero));
  EXPECT_EQ(zero.custom_mode, 0u);
  EXPECT_EQ(zero.type, 0);
  EXPECT_EQ(zero.autopilot, 0);
  EXPECT_EQ(zero.base_mode, 0);
  EXPECT_EQ(zero.system_status, 0);
  EXPECT_EQ(zero.mavlink_version, 0);
  // The trimmed frames really are trimmed (the zero-fill is exercised): HIGHRES_IMU without
  // its extension, SET_ACTUATOR_CONTROL_TARGET with target_component 0, ODOMETRY's zero tail.
  EXPECT_LT(frames[4][1], HighresImu::kMinLength);
  EXPECT_LT(frames[5][1], SetActuatorControlTarget::kMaxLength);
  EXPECT_LT(frames[7][1], Odometry::kMinLength);
  EXPECT_EQ(frames[6][1], Odometry::kMaxLength);
}

// ---------------------------------------------------------------------------------------------
// Signing.

MavlinkSecretKey KeyFromHex(const std::string& hex) {
  const Bytes bytes = FromHex(hex);
  MavlinkSecretKey key{};
  EXPECT_EQ(bytes.size(), key.size()) << hex;
  std::copy(bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(std::min(bytes.size(), key.size())),
            key.begin());
  return key;
}

// Recomputes a frame's checksum after its header or payload was changed (so that only the
// signature can tell).
void Rechecksum(Bytes* frame) {
  const std::size_t length = (*frame)[1];
  const std::uint32_t id = static_cast<std::uint32_t>((*frame)[7] | (*frame)[8] << 8 | (*frame)[9] << 16);
  std::uint16_t crc = MavlinkCrc(frame->data() + 1, kMavlinkHeaderLength - 1 + length);
  crc = MavlinkCrcAccumulate(FindMavlinkMessageInfo(id)->crc_extra, crc);
  (*frame)[kMavlinkHeaderLength + length] = static_cast<std::uint8_t>(crc & 0xFF);
  (*frame)[kMavlinkHeaderLength + length + 1] = static_cast<std::uint8_t>(crc >> 8);
}

// Our signed frames, checked by node-mavlink's MavLinkPacketSignature.matches: every genuine
// one matches; a changed payload byte (checksum recomputed), timestamp bit, link id or
// signature byte does not.
TEST(NodeMavlinkPeer, NodeMavlinkVerifiesOurSignatures) {
  RandomMessages random(7);
  MavlinkSecretKey key;
  for (auto& b : key) b = random.Byte();
  struct Case {
    Bytes frame;
    bool genuine;
    std::string what;
  };
  std::vector<Case> cases;
  const std::uint64_t starts[] = {0, 1, 0x0000FFFFFFFFULL, 0xFFFFFFFFFFF0ULL, MavlinkSigningTimestampNow()};
  for (int i = 0; i < 60; ++i) {
    MavlinkEncoder encoder(random.Byte(), random.Byte());
    encoder.set_sequence(random.Byte());
    encoder.EnableSigning(key, random.Byte(), /*use_wall_clock=*/false);
    encoder.set_signing_timestamp(starts[i % 5]);
    Bytes frame(kMavlinkMaxFrameLength);
    switch (i % 3) {
      case 0: frame.resize(encoder.Encode(random.MakeHeartbeat(), frame.data())); break;
      case 1: frame.resize(encoder.Encode(random.MakeAttitude(), frame.data())); break;
      default: frame.resize(encoder.Encode(random.MakeOdometry(), frame.data())); break;
    }
    ASSERT_EQ(frame[2], kMavlinkIncompatSigned);
    cases.push_back({frame, true, "genuine"});
    const std::size_t signature_at = frame.size() - kMavlinkSignatureLength;
    Bytes payload_changed = frame;
    payload_changed[kMavlinkHeaderLength] ^= static_cast<std::uint8_t>(1u << (i % 8));
    Rechecksum(&payload_changed);
    cases.push_back({payload_changed, false, "payload bit"});
    Bytes timestamp_changed = frame;
    timestamp_changed[signature_at + 1 + static_cast<std::size_t>(i % 6)] ^= 0x10;
    cases.push_back({timestamp_changed, false, "timestamp bit"});
    Bytes link_changed = frame;
    link_changed[signature_at] ^= 0x80;
    cases.push_back({link_changed, false, "link id bit"});
    Bytes signature_changed = frame;
    signature_changed[frame.size() - 1 - static_cast<std::size_t>(i % 6)] ^= 0x01;
    cases.push_back({signature_changed, false, "signature bit"});
  }
  std::string input;
  for (const Case& c : cases) input += Hex(c.frame) + "\n";
  std::string key_hex = Hex(Bytes(key.begin(), key.end()));
  PeerRun run = RunPeer("decode " + key_hex, input);
  ASSERT_EQ(run.exit_status, 0) << PeerFailure("decode", run);
  std::vector<json> lines = JsonLines(run.output);
  ASSERT_EQ(lines.size(), cases.size() + 1);
  EXPECT_EQ(lines.back().at("summary").at("invalid").get<int>(), 0) << "checksums are all right";
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const Case& c = cases[i];
    const std::string where = "frame " + std::to_string(i) + " (" + c.what + ", " + Hex(c.frame) + ")";
    ASSERT_TRUE(lines[i].contains("signature")) << where;
    const json& signature = lines[i].at("signature");
    EXPECT_EQ(signature.at("matches").get<bool>(), c.genuine) << where;
    const std::size_t at = c.frame.size() - kMavlinkSignatureLength;
    EXPECT_EQ(signature.at("link_id").get<int>(), c.frame[at]) << where;
    std::uint64_t timestamp = 0;
    for (std::size_t b = 0; b < 6; ++b) timestamp |= static_cast<std::uint64_t>(c.frame[at + 1 + b]) << (8 * b);
    EXPECT_EQ(signature.at("timestamp").get<std::string>(), std::to_string(timestamp)) << where;
  }
}

// Frames node-mavlink signed: our parser (with the key) accepts each, our encoder given the same
// sequence, link id and timestamp writes the same bytes, and a flipped bit anywhere is rejected.
TEST(NodeMavlinkPeer, CodecVerifiesNodeMavlinkSignatures) {
  PeerRun run = RunPeer("sign");
  ASSERT_EQ(run.exit_status, 0) << PeerFailure("sign", run);
  std::vector<json> lines = JsonLines(run.output);
  ASSERT_EQ(lines.size(), 5u) << run.output;
  // MavLinkProtocolV2.sign's Date form: (ms since 1970 - 2015-01-01) x 100.
  EXPECT_EQ(lines[0].at("timestamp").get<std::string>(), "100000");
  // 2026-12-20T04:00:00.123Z: 4371 days, 4 h and 123 ms after 2015-01-01 (python3's datetime).
  EXPECT_EQ(lines[1].at("timestamp").get<std::string>(), "37766880012300");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const json& line = lines[i];
    const Bytes frame = FromHex(line.at("hex").get<std::string>());
    const MavlinkSecretKey key = KeyFromHex(line.at("key").get<std::string>());
    const std::uint64_t timestamp = std::stoull(line.at("timestamp").get<std::string>());
    const std::string where = "frame " + std::to_string(i) + " (" + line.at("hex").get<std::string>() + ")";

    MavlinkParser parser;
    parser.RequireSigning(key, /*use_wall_clock=*/false);
    std::vector<MavlinkFrame> got;
    parser.Feed(frame.data(), frame.size(), [&](const MavlinkFrame& f) { got.push_back(f); });
    ASSERT_EQ(got.size(), 1u) << where;
    EXPECT_TRUE(got[0].signature_verified) << where;
    EXPECT_EQ(got[0].link_id, line.at("link_id").get<int>()) << where;
    EXPECT_EQ(got[0].signing_timestamp, timestamp) << where;
    EXPECT_EQ(got[0].message_id, line.at("msgid").get<std::uint32_t>()) << where;

    MavlinkEncoder encoder(line.at("sysid").get<std::uint8_t>(), line.at("compid").get<std::uint8_t>());
    encoder.set_sequence(line.at("seq").get<std::uint8_t>());
    encoder.EnableSigning(key, got[0].link_id, /*use_wall_clock=*/false);
    encoder.set_signing_timestamp(timestamp - 1);
    const MavlinkMessageInfo* info = FindMavlinkMessageInfo(got[0].message_id);
    Bytes ours(kMavlinkMaxFrameLength);
    ours.resize(encoder.EncodePayload(info->id, info->crc_extra, got[0].payload.data(),
                                      info->max_length, ours.data()));
    EXPECT_EQ(Hex(ours), line.at("hex").get<std::string>()) << where;

    // Any single flipped bit: never delivered, every byte counted as discarded.
    for (std::size_t bit = 0; bit < frame.size() * 8; ++bit) {
      Bytes flipped = frame;
      flipped[bit / 8] = static_cast<std::uint8_t>(flipped[bit / 8] ^ (1u << (bit % 8)));
      MavlinkParser fresh;
      fresh.RequireSigning(key, false);
      int delivered = 0;
      fresh.Feed(flipped.data(), flipped.size(), [&](const MavlinkFrame&) { ++delivered; });
      EXPECT_EQ(delivered, 0) << where << " bit " << bit;
      fresh.Reset();  // a frame whose length grew is still waiting for its bytes: forget them
      EXPECT_EQ(fresh.stats().discarded_bytes, flipped.size()) << where << " bit " << bit;
      if (::testing::Test::HasFailure()) return;
    }
    // With a flipped signature bit (the checksum still right) it is the signature that fails.
    Bytes forged = frame;
    forged.back() ^= 0x01;
    MavlinkParser strict;
    strict.RequireSigning(key, false);
    strict.Feed(forged.data(), forged.size(), [](const MavlinkFrame&) {});
    EXPECT_EQ(strict.stats().bad_signature, 1u) << where;
  }
}

}  // namespace
}  // namespace spinner::systems::hardware
