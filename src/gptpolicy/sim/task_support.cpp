#include "gptpolicy/sim/task_support.hpp"

#include <cmath>
#include <sstream>

#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {

std::string numbers(const double* v, std::size_t n) {
  std::ostringstream ss;
  ss.precision(9);
  for (std::size_t i = 0; i < n; ++i) ss << (i ? " " : "") << v[i];
  return ss.str();
}

Eigen::Quaterniond yaw_quat(double yaw) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

double wrap_half(double a) { return a - M_PI * std::floor((a + M_PI / 2) / M_PI); }

double uniform(std::mt19937& rng, const std::array<double, 2>& r) {
  return std::uniform_real_distribution<double>(r[0], r[1])(rng);
}

bool touched_by_arm(const SimRobot& robot, const std::string& body) {
  for (const auto& other : robot.contacts_of(body))
    for (const auto& arm : robot.arm_names())
      if (other.rfind(arm + "_", 0) == 0) return true;
  return false;
}

}  // namespace gptpolicy::sim
