// Planned right-arm motions for tests of robot backends: a tool pointing down at a position in
// the arm's base frame, and the planner's plan through such poses from the measured joints.
#pragma once

#include <array>
#include <cmath>
#include <functional>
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

//! A plan written by hand (no planner): the right arm's first joint follows offset(t) from its
//! measured position at every 10 ms sample for duration_s.
inline motion::Plan hand_made_plan(robot::Robot& robot, const std::function<double(double)>& offset,
                                   double duration_s, double start_delay_s = 0.1,
                                   double final_hold_s = 0.12) {
  motion::Plan plan;
  plan.accepted = true;
  plan.duration_s = duration_s;
  plan.start_delay_s = start_delay_s;
  plan.final_hold_s = final_hold_s;
  const auto m = robot.measure();
  motion::ArmPlan left, right;
  left.arm = "left";
  right.arm = "right";
  right.moves = true;
  const int n = static_cast<int>(std::lround(duration_s / 0.01));
  for (int k = 0; k <= n; ++k) {
    Eigen::VectorXd q = m[1].joint_pos;
    q[0] += offset(k * 0.01);
    right.times.push_back(k * 0.01);
    right.joints.push_back(q);
  }
  plan.arms = {left, right};
  return plan;
}

//! 0.2 rad from rest to rest as a half cosine: peak acceleration 0.1 (pi / T)^2.
inline std::function<double(double)> half_cosine(double duration_s) {
  return [duration_s](double t) {
    return 0.1 * (1.0 - std::cos(M_PI * std::min(t, duration_s) / duration_s));
  };
}

}  // namespace gptpolicy::test
