// Planned right-arm motions for tests of robot backends: a tool pointing down at a position in
// the arm's base frame, and the planner's plan through such poses from the measured joints.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::test {

//! Tool pointing down, jaws along base y.
inline geometry::Pose down(double x, double y, double z) {
  return *geometry::pose_from_xyzquat(std::array<double, 7>{x, y, z, 0, 1, 0, 0});
}

//! The right arm through poses (the left arm holds), planned from what the robot measures.
inline motion::Plan plan_right(robot::Robot& robot, const std::vector<geometry::Pose>& poses) {
  motion::Planner planner(robot.profile().model, robot.profile().motion);
  motion::PlanScratch scratch;
  std::vector<motion::Waypoint> way;
  for (const auto& p : poses) way.push_back({std::nullopt, p});
  const auto m = robot.measure();
  return planner.plan(way, {m[0].joint_pos, m[1].joint_pos}, robot.arm_names(), scratch);
}

}  // namespace gptpolicy::test
