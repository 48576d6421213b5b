#include "gptpolicy/geometry/rpy.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::geometry {

Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw) {
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  return q.normalized();
}

Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const double sp = std::clamp(-r(2, 0), -1.0, 1.0);
  // Near gimbal lock the (0,0)/(1,0) pair vanishes; put all of the free angle into roll.
  if (std::abs(sp) > 1.0 - 1e-12) {
    const double pitch = std::copysign(M_PI / 2.0, sp);
    const double roll = std::atan2(-r(1, 2), r(1, 1));
    return {roll, pitch, 0.0};
  }
  const double pitch = std::asin(sp);
  const double roll = std::atan2(r(2, 1), r(2, 2));
  const double yaw = std::atan2(r(1, 0), r(0, 0));
  return {roll, pitch, yaw};
}

}  // namespace gptpolicy::geometry
