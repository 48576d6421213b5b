// The tool executor: turns a validated tool call into planning, execution or an answer, and
// reports the result as F7 feedback. Nothing moves for a request that was not fully planned.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/protocol/feedback.hpp"
#include "gptpolicy/protocol/request.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::agent {

//! What a tool call did to the episode.
struct Execution {
  protocol::ToolResult result;
  bool ends_episode = false;          //!< done or give_up
  std::optional<robot::Fault> fault;  //!< a motion fault: the episode ends as "fault"
  double dispatch_wall_s = 0.0;       //!< wall time spent executing on the robot (not host work)
};

class Executor {
 public:
  explicit Executor(robot::Robot& robot);

  //! Camera models seen at a step, kept for locate_point's reference_step.
  void remember_cameras(int step, const std::vector<robot::CameraFrame>& frames);
  Execution execute(const protocol::ToolCall& call, int step);
  //! Joint-space move to the profile's home joints (gripper open), for --return-home.
  Execution return_home();

 private:
  robot::Robot& robot_;
  motion::Planner planner_;
  motion::PlanScratch scratch_;
  std::map<int, std::map<std::string, perception::CameraModel>> cameras_;

  Execution motion(const std::vector<motion::Waypoint>& waypoints, const std::string& tool,
                   bool dispatch);
  Execution gripper(const protocol::SetGripper& g);
  Execution locate(const protocol::LocatePoint& l, int step);
};

//! The plan summary shown to the model (durations, tolerances, planned TCP points, errors).
nlohmann::json plan_summary(const motion::Plan& plan, const robot::RobotProfile& profile);

}  // namespace gptpolicy::agent
