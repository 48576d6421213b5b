#include "gptpolicy/geometry/pose.hpp"

#include <cmath>
#include <limits>

#include "gptpolicy/geometry/rpy.hpp"
#include "gptpolicy/geometry/so3.hpp"

namespace gptpolicy::geometry {
namespace {

Unexpected<PoseError> fail(PoseErrorCode code, std::string message) {
  return unexpected(PoseError{code, std::move(message)});
}

bool all_finite(std::span<const double> v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

}  // namespace

Pose Pose::operator*(const Pose& child) const {
  Pose out;
  out.position = position + orientation * child.position;
  out.orientation = (orientation * child.orientation).normalized();
  return out;
}

Pose Pose::inverse() const {
  Pose out;
  out.orientation = orientation.conjugate();
  out.position = -(out.orientation * position);
  return out;
}

Eigen::Vector3d Pose::transform(const Eigen::Vector3d& point) const {
  return position + orientation * point;
}

Eigen::Isometry3d Pose::isometry() const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = orientation.toRotationMatrix();
  t.translation() = position;
  return t;
}

Expected<Pose, PoseError> pose_from_xyzquat(std::span<const double> v) {
  if (v.size() != 7)
    return fail(PoseErrorCode::wrong_length,
                "pose_xyzquat needs 7 numbers [x, y, z, qx, qy, qz, qw], got " +
                    std::to_string(v.size()));
  if (!all_finite(v))
    return fail(PoseErrorCode::non_finite, "pose_xyzquat contains a non-finite number");
  Eigen::Quaterniond q(v[6], v[3], v[4], v[5]);  // Eigen's constructor takes w first
  const double n = q.norm();
  if (!(n >= kMinQuaternionNorm))
    return fail(PoseErrorCode::zero_quaternion,
                "quaternion [qx, qy, qz, qw] is zero; give a unit quaternion, e.g. [0, 0, 0, 1]");
  Pose p;
  p.position = {v[0], v[1], v[2]};
  // A quaternion already unit to rounding is kept bit-for-bit, so normalization is idempotent.
  p.orientation = std::abs(n - 1.0) <= 4.0 * std::numeric_limits<double>::epsilon()
                      ? q
                      : Eigen::Quaterniond(q.coeffs() / n);
  return p;
}

Expected<Pose, PoseError> pose_from_xyzrpy(std::span<const double> v) {
  if (v.size() != 6)
    return fail(PoseErrorCode::wrong_length,
                "pose_xyzrpy needs 6 numbers [x, y, z, roll, pitch, yaw], got " +
                    std::to_string(v.size()));
  if (!all_finite(v))
    return fail(PoseErrorCode::non_finite, "pose_xyzrpy contains a non-finite number");
  Pose p;
  p.position = {v[0], v[1], v[2]};
  p.orientation = quaternion_from_rpy(v[3], v[4], v[5]);
  return p;
}

std::array<double, 7> to_xyzquat(const Pose& p) {
  const Eigen::Quaterniond& q = p.orientation;
  return {p.position.x(), p.position.y(), p.position.z(), q.x(), q.y(), q.z(), q.w()};
}

std::array<double, 6> to_xyzrpy(const Pose& p) {
  const Eigen::Vector3d rpy = rpy_from_quaternion(p.orientation);
  return {p.position.x(), p.position.y(), p.position.z(), rpy.x(), rpy.y(), rpy.z()};
}

Pose interpolate(const Pose& a, const Pose& b, double s) {
  Pose out;
  out.position = (1.0 - s) * a.position + s * b.position;
  out.orientation = slerp(a.orientation, b.orientation, s);
  return out;
}

double translation_distance(const Pose& a, const Pose& b) {
  return (a.position - b.position).norm();
}

double rotation_distance(const Pose& a, const Pose& b) {
  return angle_between(a.orientation, b.orientation);
}

}  // namespace gptpolicy::geometry
