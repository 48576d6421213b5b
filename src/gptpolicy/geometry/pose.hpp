// A rigid pose: position in metres and a unit quaternion. On the wire, quaternions are x y z w:
// pose_xyzquat = [x, y, z, qx, qy, qz, qw], pose_xyzrpy = [x, y, z, roll, pitch, yaw] (rpy.hpp).
#pragma once

#include <array>
#include <span>
#include <string>

#include <Eigen/Geometry>

#include "gptpolicy/expected.hpp"

namespace gptpolicy::geometry {

//! Why a number array is not a pose.
enum class PoseErrorCode { wrong_length, non_finite, zero_quaternion };

struct PoseError {
  PoseErrorCode code;
  std::string message;
};

//! Position (m) and orientation (unit quaternion) of a frame in its parent frame.
struct Pose {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();

  static Pose identity() { return {}; }
  //! Parent-from-self composed with self-from-child gives parent-from-child.
  Pose operator*(const Pose& child) const;
  Pose inverse() const;
  Eigen::Vector3d transform(const Eigen::Vector3d& point) const;
  Eigen::Isometry3d isometry() const;
};

//! Quaternions with a norm below this are rejected as zero.
inline constexpr double kMinQuaternionNorm = 1e-9;

//! [x, y, z, qx, qy, qz, qw]; finite non-zero quaternions are normalized.
Expected<Pose, PoseError> pose_from_xyzquat(std::span<const double> v);
//! [x, y, z, roll, pitch, yaw] (fixed-axis X-Y-Z, see rpy.hpp).
Expected<Pose, PoseError> pose_from_xyzrpy(std::span<const double> v);

std::array<double, 7> to_xyzquat(const Pose& p);
std::array<double, 6> to_xyzrpy(const Pose& p);

//! Eq. 2 at progress s: linear position, SLERP on the shorter arc.
Pose interpolate(const Pose& a, const Pose& b, double s);

//! Euclidean distance between positions (m).
double translation_distance(const Pose& a, const Pose& b);
//! Relative rotation angle (rad) in [0, pi].
double rotation_distance(const Pose& a, const Pose& b);

}  // namespace gptpolicy::geometry
