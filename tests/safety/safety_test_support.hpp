// Shared helpers of the safety tests: the shipped profiles, their collision models, plans from
// the real planner with tool-down targets in an arm's base frame.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/safety/collision_model.hpp"

namespace gptpolicy::safety::testing {

inline const robot::RobotProfile& profile(const std::string& name) {
  static const robot::RobotProfile yam = robot::load_robot_profile("yam");
  static const robot::RobotProfile arx = robot::load_robot_profile("arx_x5");
  return name == "yam" ? yam : arx;
}

inline CollisionModel model_of(const robot::RobotProfile& p, const SafetySettings& s) {
  std::vector<std::string> names;
  std::vector<geometry::Pose> mounts;
  for (const auto& a : p.arms) {
    names.push_back(a.name);
    mounts.push_back(a.base_in_world);
  }
  return CollisionModel::build(p.model, p.urdf, names, mounts, s);
}

//! Tool pointing down (the TCP's z axis along -z), as the oracles grasp.
inline geometry::Pose tool_down(const Eigen::Vector3d& position, double yaw = 0.0) {
  geometry::Pose p;
  p.position = position;
  p.orientation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::Quaterniond(0, 0, 1, 0);
  return p;
}

//! A world point in arm slot `arm`'s base frame.
inline geometry::Pose in_base(const robot::RobotProfile& p, int arm, const geometry::Pose& world) {
  return p.arms[static_cast<size_t>(arm)].base_in_world.inverse() * world;
}

//! One waypoint per arm (nullopt: that arm stays), planned from `measured`.
inline motion::Plan plan_to(const robot::RobotProfile& p,
                            const std::vector<std::optional<geometry::Pose>>& targets,
                            const std::vector<Eigen::VectorXd>& measured) {
  const motion::Planner planner(p.model, p.motion);
  motion::PlanScratch scratch;
  return planner.plan({motion::Waypoint(targets.begin(), targets.end())}, measured,
                      {"left", "right"}, scratch);
}

inline std::vector<Eigen::VectorXd> home2(const robot::RobotProfile& p) {
  return {p.home_joints, p.home_joints};
}

}  // namespace gptpolicy::safety::testing
