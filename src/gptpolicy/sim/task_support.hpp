// Small pieces the task kinds share: MJCF number lists, yaw quaternions and the gripper's
// half-turn symmetry, seeded draws from a range, and whether an arm touches a body.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <random>
#include <string>

namespace gptpolicy::sim {

class SimRobot;

//! n numbers separated by spaces, 9 significant digits (MJCF attributes).
std::string numbers(const double* v, std::size_t n);
//! A turn about the world vertical.
Eigen::Quaterniond yaw_quat(double yaw);
//! yaw in [-pi/2, pi/2): a parallel gripper is the same after a half turn.
double wrap_half(double a);
//! A uniform draw from [r[0], r[1]].
double uniform(std::mt19937& rng, const std::array<double, 2>& r);
//! Whether a body of any arm ("<arm>_...") touches the body now.
bool touched_by_arm(const SimRobot& robot, const std::string& body);

}  // namespace gptpolicy::sim
