#include "spinner/systems/estimators/deskew.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems::estimators {

Deskewer::Deskewer(const Eigen::Isometry3d& X_IL) : X_IL_(X_IL) {
  const Eigen::Matrix3d R = X_IL.linear();
  if (!X_IL.matrix().allFinite() || (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-9 ||
      R.determinant() < 0.0) {
    throw std::invalid_argument("Deskewer: X_IL must be a finite rigid transform (orthonormal rotation)");
  }
  X_LI_ = X_IL_.inverse(Eigen::Isometry);
}

void Deskewer::Deskew(const PointCloud& cloud, const std::vector<ImuPose>& poses, PointCloud* out) const {
  Deskew(cloud, poses, cloud.frame_start_time_s + cloud.frame_duration_s, out);
}

void Deskewer::Deskew(const PointCloud& cloud, const std::vector<ImuPose>& poses, double t_end,
                      PointCloud* out) const {
  // Tolerance for the float time offsets (~1e-8 s at 0.1 s).
  constexpr double kSlack = 1e-6;
  const auto outside = [&](double t) {
    std::ostringstream os;
    os << "Deskewer::Deskew: time " << t << " of frame " << cloud.frame_index << " is outside the IMU poses";
    if (!poses.empty()) os << " [" << poses.front().t << ", " << poses.back().t << "]";
    throw std::out_of_range(os.str());
  };
  if (poses.empty() || t_end < poses.front().t - kSlack || t_end > poses.back().t + kSlack) outside(t_end);

  if (out != &cloud) {
    out->frame_index = cloud.frame_index;
    out->frame_start_time_s = cloud.frame_start_time_s;
    out->frame_duration_s = cloud.frame_duration_s;
    out->num_emitted = cloud.num_emitted;
    out->points.resize(cloud.points.size());
  }
  const size_t n_poses = poses.size();
  const auto pose_at = [&](double t, size_t* cursor) {
    if (n_poses == 1) return poses.front();
    size_t j = *cursor;
    if (j + 1 >= n_poses || t < poses[j].t) {  // out of order: search
      const auto it = std::upper_bound(poses.begin(), poses.end(), t,
                                       [](double v, const ImuPose& p) { return v < p.t; });
      j = it == poses.begin() ? 0 : static_cast<size_t>(it - poses.begin()) - 1;
    }
    while (j + 2 < n_poses && t > poses[j + 1].t) ++j;
    j = std::min(j, n_poses - 2);
    *cursor = j;
    return InterpolatePose(poses[j], poses[j + 1], t);
  };
  size_t cursor = 0;
  const ImuPose end = pose_at(t_end, &cursor);
  // X_LeI(t) = X_IL^-1 X_WI(t_e)^-1, applied after X_WI(t_i) X_IL.
  Eigen::Isometry3d X_IeW = Eigen::Isometry3d::Identity();
  X_IeW.linear() = end.q_WI.conjugate().toRotationMatrix();
  X_IeW.translation() = -(X_IeW.linear() * end.p_W);
  const Eigen::Isometry3d X_LeW = X_LI_ * X_IeW;
  cursor = 0;
  for (size_t i = 0; i < cloud.points.size(); ++i) {
    const LidarPoint& q = cloud.points[i];
    const double t = cloud.frame_start_time_s + static_cast<double>(q.time_offset_s);
    if (t < poses.front().t - kSlack || t > poses.back().t + kSlack) outside(t);
    const ImuPose pose = pose_at(t, &cursor);
    const Eigen::Vector3d p_I = X_IL_ * Eigen::Vector3d(q.x, q.y, q.z);
    const Eigen::Vector3d p_W = pose.q_WI * p_I + pose.p_W;
    const Eigen::Vector3d p_Le = X_LeW * p_W;
    LidarPoint& o = out->points[i];
    o = q;
    o.x = static_cast<float>(p_Le.x());
    o.y = static_cast<float>(p_Le.y());
    o.z = static_cast<float>(p_Le.z());
  }
}

}  // namespace spinner::systems::estimators
