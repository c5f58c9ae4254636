#include "spinner/systems/hardware/mavlink_messages.h"

#include <cstring>

namespace spinner::systems::hardware {
namespace {

// Little-endian field writers and readers, independent of the host's byte order. Each
// advances its cursor, so a message is packed by listing its fields in wire order.
class Writer {
 public:
  explicit Writer(std::uint8_t* out) : out_(out) {}
  void U8(std::uint8_t v) { *out_++ = v; }
  void I8(std::int8_t v) { U8(static_cast<std::uint8_t>(v)); }
  void U16(std::uint16_t v) { Bytes(v, 2); }
  void U32(std::uint32_t v) { Bytes(v, 4); }
  void I32(std::int32_t v) { U32(static_cast<std::uint32_t>(v)); }
  void U64(std::uint64_t v) { Bytes(v, 8); }
  void F32(float v) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    U32(bits);
  }
  template <std::size_t N>
  void F32(const std::array<float, N>& v) {
    for (float x : v) F32(x);
  }

 private:
  void Bytes(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) *out_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  std::uint8_t* out_;
};

class Reader {
 public:
  explicit Reader(const std::uint8_t* in) : in_(in) {}
  std::uint8_t U8() { return *in_++; }
  std::int8_t I8() { return static_cast<std::int8_t>(U8()); }
  std::uint16_t U16() { return static_cast<std::uint16_t>(Bytes(2)); }
  std::uint32_t U32() { return static_cast<std::uint32_t>(Bytes(4)); }
  std::int32_t I32() { return static_cast<std::int32_t>(U32()); }
  std::uint64_t U64() { return Bytes(8); }
  float F32() {
    const std::uint32_t bits = U32();
    float v = 0;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  }
  template <std::size_t N>
  void F32(std::array<float, N>* v) {
    for (float& x : *v) x = F32();
  }

 private:
  std::uint64_t Bytes(int n) {
    std::uint64_t v = 0;
    for (int i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(*in_++) << (8 * i);
    return v;
  }
  const std::uint8_t* in_;
};

template <typename M>
constexpr MavlinkMessageInfo InfoOf(const char* name) {
  return MavlinkMessageInfo{M::kMessageId, name, M::kCrcExtra,
                            static_cast<std::uint8_t>(M::kMinLength),
                            static_cast<std::uint8_t>(M::kMaxLength)};
}

const MavlinkMessageInfo kInfos[kMavlinkMessageCount] = {
    InfoOf<Heartbeat>("HEARTBEAT"),
    InfoOf<Attitude>("ATTITUDE"),
    InfoOf<HighresImu>("HIGHRES_IMU"),
    InfoOf<SetActuatorControlTarget>("SET_ACTUATOR_CONTROL_TARGET"),
    InfoOf<EscStatus>("ESC_STATUS"),
    InfoOf<Odometry>("ODOMETRY"),
};

}  // namespace

const MavlinkMessageInfo* MavlinkMessageInfos() { return kInfos; }

const MavlinkMessageInfo* FindMavlinkMessageInfo(std::uint32_t message_id) {
  for (const MavlinkMessageInfo& info : kInfos) {
    if (info.id == message_id) return &info;
  }
  return nullptr;
}

void PackPayload(const Heartbeat& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U32(m.custom_mode);
  w.U8(m.type);
  w.U8(m.autopilot);
  w.U8(m.base_mode);
  w.U8(m.system_status);
  w.U8(m.mavlink_version);
}

void UnpackPayload(const std::uint8_t* payload, Heartbeat* m) {
  Reader r(payload);
  m->custom_mode = r.U32();
  m->type = r.U8();
  m->autopilot = r.U8();
  m->base_mode = r.U8();
  m->system_status = r.U8();
  m->mavlink_version = r.U8();
}

void PackPayload(const Attitude& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U32(m.time_boot_ms);
  w.F32(m.roll);
  w.F32(m.pitch);
  w.F32(m.yaw);
  w.F32(m.rollspeed);
  w.F32(m.pitchspeed);
  w.F32(m.yawspeed);
}

void UnpackPayload(const std::uint8_t* payload, Attitude* m) {
  Reader r(payload);
  m->time_boot_ms = r.U32();
  m->roll = r.F32();
  m->pitch = r.F32();
  m->yaw = r.F32();
  m->rollspeed = r.F32();
  m->pitchspeed = r.F32();
  m->yawspeed = r.F32();
}

void PackPayload(const HighresImu& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U64(m.time_usec);
  for (float v : {m.xacc, m.yacc, m.zacc, m.xgyro, m.ygyro, m.zgyro, m.xmag, m.ymag, m.zmag,
                  m.abs_pressure, m.diff_pressure, m.pressure_alt, m.temperature}) {
    w.F32(v);
  }
  w.U16(m.fields_updated);
  w.U8(m.id);
}

void UnpackPayload(const std::uint8_t* payload, HighresImu* m) {
  Reader r(payload);
  m->time_usec = r.U64();
  for (float* v : {&m->xacc, &m->yacc, &m->zacc, &m->xgyro, &m->ygyro, &m->zgyro, &m->xmag,
                   &m->ymag, &m->zmag, &m->abs_pressure, &m->diff_pressure, &m->pressure_alt,
                   &m->temperature}) {
    *v = r.F32();
  }
  m->fields_updated = r.U16();
  m->id = r.U8();
}

void PackPayload(const SetActuatorControlTarget& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U64(m.time_usec);
  w.F32(m.controls);
  w.U8(m.group_mlx);
  w.U8(m.target_system);
  w.U8(m.target_component);
}

void UnpackPayload(const std::uint8_t* payload, SetActuatorControlTarget* m) {
  Reader r(payload);
  m->time_usec = r.U64();
  r.F32(&m->controls);
  m->group_mlx = r.U8();
  m->target_system = r.U8();
  m->target_component = r.U8();
}

void PackPayload(const EscStatus& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U64(m.time_usec);
  for (std::int32_t v : m.rpm) w.I32(v);
  w.F32(m.voltage);
  w.F32(m.current);
  w.U8(m.index);
}

void UnpackPayload(const std::uint8_t* payload, EscStatus* m) {
  Reader r(payload);
  m->time_usec = r.U64();
  for (std::int32_t& v : m->rpm) v = r.I32();
  r.F32(&m->voltage);
  r.F32(&m->current);
  m->index = r.U8();
}

void PackPayload(const Odometry& m, std::uint8_t* payload) {
  Writer w(payload);
  w.U64(m.time_usec);
  w.F32(m.x);
  w.F32(m.y);
  w.F32(m.z);
  w.F32(m.q);
  for (float v : {m.vx, m.vy, m.vz, m.rollspeed, m.pitchspeed, m.yawspeed}) w.F32(v);
  w.F32(m.pose_covariance);
  w.F32(m.velocity_covariance);
  w.U8(m.frame_id);
  w.U8(m.child_frame_id);
  w.U8(m.reset_counter);
  w.U8(m.estimator_type);
  w.I8(m.quality);
}

void UnpackPayload(const std::uint8_t* payload, Odometry* m) {
  Reader r(payload);
  m->time_usec = r.U64();
  m->x = r.F32();
  m->y = r.F32();
  m->z = r.F32();
  r.F32(&m->q);
  for (float* v : {&m->vx, &m->vy, &m->vz, &m->rollspeed, &m->pitchspeed, &m->yawspeed}) {
    *v = r.F32();
  }
  r.F32(&m->pose_covariance);
  r.F32(&m->velocity_covariance);
  m->frame_id = r.U8();
  m->child_frame_id = r.U8();
  m->reset_counter = r.U8();
  m->estimator_type = r.U8();
  m->quality = r.I8();
}

}  // namespace spinner::systems::hardware
