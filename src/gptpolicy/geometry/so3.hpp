// Rotations: SO(3) exponential and logarithm, relative angles and interpolation (paper Eq. 2).
#pragma once

#include <Eigen/Geometry>

namespace gptpolicy::geometry {

//! Below this relative angle (rad) SLERP falls back to normalized linear interpolation.
inline constexpr double kNlerpThreshold = 1e-6;

//! Rotation vector (axis * angle, |angle| <= pi) of a unit quaternion: Log(R)^vee.
Eigen::Vector3d log_map(const Eigen::Quaterniond& q);

//! Unit quaternion of a rotation vector: Exp(w^).
Eigen::Quaterniond exp_map(const Eigen::Vector3d& w);

//! Rotation angle in [0, pi] of a^-1 b, the norm of Log(R_a^T R_b).
double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

//! True when the relative angle of a and b is below kNlerpThreshold: slerp then uses nlerp.
bool slerp_uses_nlerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);

//! R_a Exp(s Log(R_a^T R_b)) along the shorter arc (paper Eq. 2); nlerp when a ~ b.
Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double s);

//! Normalized linear interpolation on the same hemisphere as a.
Eigen::Quaterniond nlerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double s);

//! The representative with w >= 0 (q and -q are the same rotation).
Eigen::Quaterniond canonical(const Eigen::Quaterniond& q);

}  // namespace gptpolicy::geometry
