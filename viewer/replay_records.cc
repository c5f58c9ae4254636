#include "spinner/viewer/replay_records.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace spinner::viewer {
namespace {

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
              "the replay's records are little-endian; they are written as the host stores them");

// Appends a value as its bytes (the host is little-endian).
template <class T>
void Put(Bytes* out, T value) {
  const std::size_t at = out->size();
  out->resize(at + sizeof(T));
  std::memcpy(out->data() + at, &value, sizeof(T));
}

void Put3(Bytes* out, const Eigen::Vector3f& p) {
  Put(out, p.x());
  Put(out, p.y());
  Put(out, p.z());
}

void PutPoints(Bytes* out, const std::vector<Eigen::Vector3f>& points) {
  for (const Eigen::Vector3f& p : points) Put3(out, p);
}

void Pad4(Bytes* out) {
  while (out->size() % 4 != 0) out->push_back(0);
}

[[noreturn]] void Bad(const char* record, const std::string& what) {
  throw std::invalid_argument(std::string(record) + " record: " + what);
}

// Reads values from a payload at increasing offsets, checking its size.
class Reader {
 public:
  Reader(const char* record, const std::uint8_t* payload, std::size_t bytes)
      : record_(record), p_(payload), bytes_(bytes) {}
  template <class T>
  T Get() {
    Need(sizeof(T));
    T v;
    std::memcpy(&v, p_ + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  Eigen::Vector3f Get3() {
    const float x = Get<float>(), y = Get<float>(), z = Get<float>();
    return {x, y, z};
  }
  std::vector<Eigen::Vector3f> GetPoints(std::uint32_t n) {
    Need(std::size_t{12} * n);
    std::vector<Eigen::Vector3f> out(n);
    for (auto& p : out) p = Get3();
    return out;
  }
  void Need(std::size_t n) const {
    if (at_ + n > bytes_) {
      std::ostringstream os;
      os << "the payload has " << bytes_ << " bytes, but its fields need at least " << at_ + n;
      Bad(record_, os.str());
    }
  }
  // The rest is at most 3 bytes of padding.
  void End() const {
    if (bytes_ % 4 != 0 || bytes_ - at_ > 3) {
      std::ostringstream os;
      os << "the payload has " << bytes_ << " bytes, but its fields end at " << at_
         << " (a payload is its fields zero-padded to a multiple of 4)";
      Bad(record_, os.str());
    }
  }

 private:
  const char* record_;
  const std::uint8_t* p_;
  std::size_t bytes_, at_ = 0;
};

void CheckSame(const char* record, const char* a, std::size_t na, const char* b, std::size_t nb) {
  if (na != nb) {
    Bad(record, std::string(a) + " has " + std::to_string(na) + " points but " + b + " has " + std::to_string(nb));
  }
}

std::uint32_t Count(const char* record, std::size_t n) {
  if (n > std::numeric_limits<std::uint32_t>::max()) Bad(record, "more than 2^32 - 1 points");
  return static_cast<std::uint32_t>(n);
}

}  // namespace

void EncodePose(const PoseRecord& r, Bytes* out) {
  out->clear();
  Put(out, r.t);
  Put3(out, r.true_p);
  for (int i = 0; i < 4; ++i) Put(out, r.true_q[i]);
  Put3(out, r.est_p);
  for (int i = 0; i < 4; ++i) Put(out, r.est_q[i]);
  for (const Eigen::Vector3f* v : {&r.ref_p, &r.v_W, &r.omega_B, &r.rotor_rad_s}) Put3(out, *v);
}

PoseRecord DecodePose(const std::uint8_t* payload, std::size_t bytes) {
  if (bytes != kPoseRecordBytes) {
    Bad("poses", "the payload has " + std::to_string(bytes) + " bytes, not " + std::to_string(kPoseRecordBytes));
  }
  Reader in("poses", payload, bytes);
  PoseRecord r;
  r.t = in.Get<double>();
  r.true_p = in.Get3();
  for (int i = 0; i < 4; ++i) r.true_q[i] = in.Get<float>();
  r.est_p = in.Get3();
  for (int i = 0; i < 4; ++i) r.est_q[i] = in.Get<float>();
  r.ref_p = in.Get3();
  r.v_W = in.Get3();
  r.omega_B = in.Get3();
  r.rotor_rad_s = in.Get3();
  return r;
}

void EncodeHorizon(const HorizonRecord& r, Bytes* out) {
  CheckSame("horizon", "p", r.p.size(), "ref", r.ref.size());
  out->clear();
  Put(out, r.t);
  Put(out, r.solve_ms);
  Put(out, r.status);
  Put(out, Count("horizon", r.p.size()));
  PutPoints(out, r.p);
  PutPoints(out, r.ref);
}

HorizonRecord DecodeHorizon(const std::uint8_t* payload, std::size_t bytes) {
  Reader in("horizon", payload, bytes);
  HorizonRecord r;
  r.t = in.Get<double>();
  r.solve_ms = in.Get<float>();
  r.status = in.Get<std::uint32_t>();
  const auto n = in.Get<std::uint32_t>();
  r.p = in.GetPoints(n);
  r.ref = in.GetPoints(n);
  in.End();
  return r;
}

void EncodeFrame(const FrameRecord& r, Bytes* out) {
  const std::size_t n = r.raw.size();
  CheckSame("frames", "raw", n, "deskewed", r.deskewed.size());
  CheckSame("frames", "raw", n, "point_t", r.point_t.size());
  if (n % 2 != 0) Bad("frames", "a frame must have an even number of points, got " + std::to_string(n));
  if (!(r.t >= r.t_start)) {
    Bad("frames", "t (" + std::to_string(r.t) + ") is before t_start (" + std::to_string(r.t_start) + ")");
  }
  float extent = 0.0f;
  for (const auto* points : {&r.raw, &r.deskewed}) {
    for (const Eigen::Vector3f& p : *points) {
      const float e = (p - r.origin).cwiseAbs().maxCoeff();
      if (!std::isfinite(e)) Bad("frames", "a point or the origin is not finite");
      extent = std::max(extent, e);
    }
  }
  const float scale = std::max(extent / 32767.0f, kMinFrameScale);
  out->clear();
  out->reserve(40 + 14 * n);
  Put(out, r.t);
  Put(out, r.t_start);
  Put(out, Count("frames", n));
  Put(out, r.frame_index);
  Put3(out, r.origin);
  Put(out, scale);
  for (const auto* points : {&r.raw, &r.deskewed}) {
    for (const Eigen::Vector3f& p : *points) {
      for (int i = 0; i < 3; ++i) {
        const float q = std::round((p[i] - r.origin[i]) / scale);
        Put(out, static_cast<std::int16_t>(std::clamp(q, -32767.0f, 32767.0f)));
      }
    }
  }
  const double span = r.t - r.t_start;
  for (const double ti : r.point_t) {
    const double u = span > 0.0 ? std::round(65535.0 * (ti - r.t_start) / span) : 0.0;
    Put(out, static_cast<std::uint16_t>(std::clamp(std::isfinite(u) ? u : 0.0, 0.0, 65535.0)));
  }
  Pad4(out);
}

FrameRecord DecodeFrame(const std::uint8_t* payload, std::size_t bytes) {
  Reader in("frames", payload, bytes);
  FrameRecord r;
  r.t = in.Get<double>();
  r.t_start = in.Get<double>();
  const auto n = in.Get<std::uint32_t>();
  r.frame_index = in.Get<std::uint32_t>();
  r.origin = in.Get3();
  r.scale = in.Get<float>();
  in.Need(std::size_t{14} * n);
  for (auto* points : {&r.raw, &r.deskewed}) {
    points->resize(n);
    for (Eigen::Vector3f& p : *points) {
      for (int i = 0; i < 3; ++i) p[i] = r.origin[i] + r.scale * static_cast<float>(in.Get<std::int16_t>());
    }
  }
  r.point_t.resize(n);
  for (double& ti : r.point_t) ti = r.t_start + in.Get<std::uint16_t>() / 65535.0 * (r.t - r.t_start);
  in.End();
  return r;
}

void EncodeMap(const MapRecord& r, Bytes* out) {
  out->clear();
  Put(out, r.t);
  Put(out, Count("lio_map", r.added.size()));
  Put(out, r.total);
  PutPoints(out, r.added);
}

MapRecord DecodeMap(const std::uint8_t* payload, std::size_t bytes) {
  Reader in("lio_map", payload, bytes);
  MapRecord r;
  r.t = in.Get<double>();
  const auto n = in.Get<std::uint32_t>();
  r.total = in.Get<std::uint32_t>();
  r.added = in.GetPoints(n);
  in.End();
  return r;
}

void EncodeOccupancy(const OccupancyRecord& r, Bytes* out) {
  out->clear();
  Put(out, r.t);
  Put(out, r.voxel_m);
  Put(out, Count("occupancy", r.added.size()));
  Put(out, Count("occupancy", r.removed.size()));
  PutPoints(out, r.added);
  PutPoints(out, r.removed);
}

OccupancyRecord DecodeOccupancy(const std::uint8_t* payload, std::size_t bytes) {
  Reader in("occupancy", payload, bytes);
  OccupancyRecord r;
  r.t = in.Get<double>();
  r.voxel_m = in.Get<float>();
  const auto na = in.Get<std::uint32_t>();
  const auto nr = in.Get<std::uint32_t>();
  r.added = in.GetPoints(na);
  r.removed = in.GetPoints(nr);
  in.End();
  return r;
}

void EncodePlan(const PlanRecord& r, Bytes* out) {
  out->clear();
  Put(out, r.t);
  Put(out, r.t_begin);
  Put(out, r.t_end);
  Put(out, Count("plans", r.p.size()));
  Put(out, std::uint32_t{0});
  PutPoints(out, r.p);
}

PlanRecord DecodePlan(const std::uint8_t* payload, std::size_t bytes) {
  Reader in("plans", payload, bytes);
  PlanRecord r;
  r.t = in.Get<double>();
  r.t_begin = in.Get<double>();
  r.t_end = in.Get<double>();
  const auto n = in.Get<std::uint32_t>();
  in.Get<std::uint32_t>();  // reserved
  r.p = in.GetPoints(n);
  in.End();
  return r;
}

double RecordTime(const std::uint8_t* payload, std::size_t bytes) {
  if (bytes < 8) Bad("a", "the payload has " + std::to_string(bytes) + " bytes, less than its f64 time");
  double t;
  std::memcpy(&t, payload, 8);
  return t;
}

std::vector<Bytes> ReadRecordFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("ReadRecordFile: cannot open '" + path + "'");
  std::vector<Bytes> records;
  for (;;) {
    std::uint32_t n = 0;
    in.read(reinterpret_cast<char*>(&n), 4);
    if (in.gcount() == 0) break;
    if (in.gcount() != 4) throw std::runtime_error("ReadRecordFile: '" + path + "' ends inside a length prefix");
    if (n % 4 != 0) {
      throw std::runtime_error("ReadRecordFile: '" + path + "': record " + std::to_string(records.size()) +
                               " has a length of " + std::to_string(n) + ", not a multiple of 4");
    }
    Bytes payload(n);
    in.read(reinterpret_cast<char*>(payload.data()), n);
    if (static_cast<std::uint32_t>(in.gcount()) != n) {
      throw std::runtime_error("ReadRecordFile: '" + path + "' ends inside record " + std::to_string(records.size()));
    }
    records.push_back(std::move(payload));
  }
  return records;
}

}  // namespace spinner::viewer
