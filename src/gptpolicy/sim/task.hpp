// Simulated tasks: scene objects, seeded reset, success check. Task data lives in assets/tasks/.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {

struct BlockSpec {
  std::string name;
  Eigen::Vector3d half_size;
  Eigen::Vector4d rgba;
  double mass = 0.05;
  std::optional<Eigen::Vector3d> target;  //!< world x, y (m) and yaw (rad) of its slot
  nlohmann::json start;                   //!< optional own start region {"x": [..], "y": [..]}
};

struct SuccessRule {
  double position_tolerance_m = 0.015;
  double yaw_tolerance_rad = 0.261799;
  double rest_height_tolerance_m = 0.005;
  double gripper_open_min = 0.5;
};

//! The outcome of a task's checker on the final scene (privileged state).
struct TaskCheck {
  bool has_criterion = false;
  bool success = false;
  nlohmann::json details;
};

//! Heading (rad) of a body's x axis about the world vertical.
double block_yaw(const Eigen::Quaterniond& q);
//! yaw in [-pi/4, pi/4]: a cube looks the same after a quarter turn.
double quarter_turn_wrap(double yaw);

class Task {
 public:
  virtual ~Task() = default;
  const std::string& id() const { return id_; }
  const std::string& title() const { return title_; }
  const std::string& instruction() const { return instruction_; }
  const std::vector<BlockSpec>& blocks() const { return blocks_; }
  //! MJCF bodies of the task's objects (free blocks).
  std::string objects_xml() const;
  //! Seeded initial state: arms home, objects at seeded poses, settled. Same seed, same state.
  virtual void reset(SimRobot& robot, std::uint32_t seed) const;
  virtual TaskCheck check(SimRobot& robot) const;
  //! The goal layout seen by the top camera (blocks at their targets, arms home).
  perception::Image render_goal(const robot::RobotProfile& profile, int width = 640,
                                int height = 480) const;
  bool has_targets() const { return success_.has_value(); }
  const std::optional<SuccessRule>& success_rule() const { return success_; }

 protected:
  explicit Task(const nlohmann::json& spec);
  std::string id_, title_, instruction_;
  std::vector<BlockSpec> blocks_;
  nlohmann::json placement_;
  std::optional<SuccessRule> success_;
};

//! The task named id (assets/tasks/<id>.json). Throws std::invalid_argument listing the tasks.
std::unique_ptr<Task> make_task(const std::string& id);
//! Ids of every task file in assets/tasks/.
std::vector<std::string> task_ids();

}  // namespace gptpolicy::sim
