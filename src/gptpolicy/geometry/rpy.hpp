// Roll-pitch-yaw angles. Convention (as URDF and ROS): fixed-axis X-Y-Z, so
// R = Rz(yaw) * Ry(pitch) * Rx(roll); roll, yaw in (-pi, pi], pitch in [-pi/2, pi/2].
#pragma once

#include <Eigen/Geometry>

namespace gptpolicy::geometry {

//! Quaternion of R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond quaternion_from_rpy(double roll, double pitch, double yaw);

//! (roll, pitch, yaw) of a unit quaternion; at pitch = +-pi/2 roll absorbs the free angle, yaw = 0.
Eigen::Vector3d rpy_from_quaternion(const Eigen::Quaterniond& q);

}  // namespace gptpolicy::geometry
