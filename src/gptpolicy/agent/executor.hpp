// The tool executor: turns a validated tool call into planning, execution or an answer, and
// reports the result as F7 feedback. Nothing moves for a request that was not fully planned.
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/agent/episode_safety.hpp"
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
  //! safety: the episode's safety layer (not owned, must outlive this); nullptr builds one of
  //! its own from the robot's profile, so that every plan is checked.
  explicit Executor(robot::Robot& robot, EpisodeSafety* safety = nullptr);
  EpisodeSafety& safety() { return *safety_; }

  //! Camera models seen at a step, kept for locate_point's reference_step, and the depth images
  //! of the latest step when the robot captured them.
  void remember_cameras(int step, const std::vector<robot::CameraFrame>& frames);
  Execution execute(const protocol::ToolCall& call, int step);
  //! Joint-space move to the profile's home joints (gripper open), for --return-home.
  Execution return_home();

 private:
  robot::Robot& robot_;
  motion::Planner planner_;
  motion::PlanScratch scratch_;
  std::unique_ptr<EpisodeSafety> owned_safety_;
  EpisodeSafety* safety_ = nullptr;
  safety::CheckScratch check_scratch_;
  std::map<int, std::map<std::string, perception::CameraModel>> cameras_;
  std::map<std::string, perception::DepthImage> depth_;  //!< the latest observation's, if any
  int depth_step_ = -1;

  Execution motion(const std::vector<motion::Waypoint>& waypoints, const std::string& tool,
                   bool dispatch);
  //! Joints more than the seed tolerance outside their limits: a joint-space move back inside
  //! instead of the request, reported to the model (the request may be sent again).
  Execution recover(const std::string& tool, const std::vector<robot::ArmMeasurement>& state);
  //! The safety verdict of an accepted plan from q (nullopt: the checks are off).
  std::optional<safety::SafetyVerdict> check(const motion::Plan& plan,
                                             const std::vector<Eigen::VectorXd>& q);
  Execution gripper(const protocol::SetGripper& g);
  //! move_base, turn_head, move_waist (issue 14): planned, checked (base footprint and the arms
  //! at the moved mounts against the scene), then streamed.
  Execution body_motion(const protocol::MoveBody& b, const std::string& tool);
  //! The model's arm bases now (a mobile body moves them); a no-op for fixed arms.
  void sync_mounts();
  Execution locate(const protocol::LocatePoint& l, int step);
};

//! A joint-space move of every arm from start to target along one progress profile within the
//! profile's joint rate limits (arms whose target is their start stay idle); always accepted.
motion::Plan joint_space_plan(const robot::RobotProfile& profile,
                              const std::vector<std::string>& arms,
                              const std::vector<Eigen::VectorXd>& start,
                              const std::vector<Eigen::VectorXd>& target);

//! Where a recovery moves joints outside their limits: that far inside them (rad).
inline constexpr double kRecoveryMarginRad = 0.02;

//! The plan summary shown to the model (durations, tolerances, planned TCP points, errors).
nlohmann::json plan_summary(const motion::Plan& plan, const robot::RobotProfile& profile);

}  // namespace gptpolicy::agent
