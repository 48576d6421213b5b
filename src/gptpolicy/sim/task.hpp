// Simulated tasks: what every task is (assets/tasks/<id>.json: title, instruction per context
// condition, the conditions it supports, how its references are made, its documented thresholds)
// and what each kind of task adds in code (objects, seeded reset, success check with task
// progress, scripted oracle). Kinds are registered by name in task.cpp; the runner and the CLI
// only see this interface.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/scene_actor.hpp"
#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {

//! The outcome of a task's checker on the final scene (privileged state).
struct TaskCheck {
  bool has_criterion = false;
  bool success = false;
  double progress = 0.0;  //!< task progress in [0, 1] (paper Table 2); 1 when success
  nlohmann::json details;
};

//! A scripted policy with privileged simulator state: replies with the same JSON tool calls a
//! model sends, one decision at a time, through the same executor. Its `note`s become the stage
//! annotations of `demo record`.
class Oracle {
 public:
  virtual ~Oracle() = default;
  //! The next reply, as a model's text.
  virtual std::string next_reply() = 0;
};

//! What every task file says, beside the fields of its kind.
struct TaskInfo {
  std::string id, title;
  std::string kind = "blocks";  //!< the registered kind that reads the rest of the file
  //! condition ("none", "goal_image", "robot_video", ...; "demonstration" stands for the three
  //! demonstration conditions) -> instruction; "none" is always present.
  std::map<std::string, std::string> instructions;
  //! The context conditions the task supports with its own references (always "none").
  std::vector<std::string> conditions;
  //! condition -> how its reference is made, e.g. {"robot_video": {"seed": 1000, "cameras":
  //! ["top"], "keyframes": 13}}; free-form for the reference generator.
  nlohmann::json references = nlohmann::json::object();
  std::string success;   //!< the success check in words
  std::string progress;  //!< what the task-progress measure counts
  nlohmann::json thresholds = nlohmann::json::object();  //!< the check's documented numbers
  //! An interactive task (issue 13; the file's "interaction" object): a simulated human acts
  //! while the model decides, and simulated time runs on during each decision.
  bool interactive = false;
  //! The think time of an offline policy (scripted, noop, replay), which has no latency of
  //! its own, in an interactive task (s; "interaction.offline_think_time_s").
  double offline_think_time_s = 0.0;
  //! The scene the task is built in (assets/scenes/<scene>.xml; "scene" in the file): a robot
  //! profile runs it only when its own "scene" is the same (tabletop rigs, the mobile room).
  std::string scene = "tabletop";
};

//! The common fields of a task file; throws std::runtime_error naming the field ("task: field
//! \"instructions.none\": is missing").
TaskInfo parse_task_info(const nlohmann::json& spec);

class Task {
 public:
  virtual ~Task() = default;
  const TaskInfo& info() const { return info_; }
  const std::string& id() const { return info_.id; }
  const std::string& title() const { return info_.title; }
  //! The instruction of the None condition.
  const std::string& instruction() const { return info_.instructions.at("none"); }
  //! The instruction for a condition: its own, else "demonstration" for a demonstration
  //! condition, else the None one.
  const std::string& instruction_for(const std::string& condition) const;
  bool supports(const std::string& condition) const;

  //! MJCF bodies of the task's objects (inserted into the scene's worldbody).
  virtual std::string objects_xml() const = 0;
  //! Seeded initial state: arms home, objects at seeded poses, settled. Same seed, same state.
  virtual void reset(SimRobot& robot, std::uint32_t seed) const = 0;
  //! Success and progress on the current scene.
  virtual TaskCheck check(SimRobot& robot) const = 0;
  //! The scripted oracle for an episode in robot (reset already), or nullptr when it has none.
  virtual std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const;
  bool has_oracle() const { return has_oracle_; }
  //! The goal the top camera sees for this seed (a layout from the seed, arms home). Throws
  //! std::logic_error for a task without a goal image.
  virtual perception::Image render_goal(const robot::RobotProfile& profile, std::uint32_t seed,
                                        int width = 640, int height = 480) const;
  bool has_goal_image() const { return supports("goal_image"); }
  //! Bodies of the task's objects the simulated human demonstrator may grasp (their welds are
  //! compiled into the human demonstration's scene); empty for a task without one.
  virtual std::vector<std::string> human_graspable() const { return {}; }
  //! The scripted human demonstration on robot's scene after reset(robot, seed) (the hand's
  //! path and grasps; privileged state allowed). Throws std::logic_error for a task without one.
  virtual HumanScript human_script(SimRobot& robot, std::uint32_t seed) const;
  //! The simulated human of an interactive task for an episode on robot after reset(robot, seed):
  //! the caller sets it on the robot (set_scene_actor) and keeps it alive while the robot runs.
  //! nullptr for a task without one.
  virtual std::unique_ptr<SceneActor> make_actor(SimRobot& robot, std::uint32_t seed) const;
  //! Whether `demo human` can render this task.
  virtual bool has_human_demo() const { return false; }
  //! The `gptpolicy tasks --json` entry: id, title, kind, conditions, instructions, success,
  //! progress, thresholds, references, oracle, interactive (and offline_think_time_s).
  nlohmann::json describe() const;

 protected:
  Task(TaskInfo info, bool has_oracle) : info_(std::move(info)), has_oracle_(has_oracle) {}
  TaskInfo info_;
  bool has_oracle_ = false;
};

//! Builds a task of one kind from its whole file and its parsed common fields; throws
//! std::runtime_error naming the field.
using TaskFactory = std::unique_ptr<Task> (*)(const nlohmann::json& spec, TaskInfo info);
//! Registered kinds (task.cpp): "blocks", ...
const std::map<std::string, TaskFactory>& task_kinds();

//! The task named id (assets/tasks/<id>.json). Throws std::invalid_argument listing the tasks,
//! std::runtime_error naming the file and field of a broken one.
std::unique_ptr<Task> make_task(const std::string& id);
//! The task a spec describes (tests, tools); throws std::runtime_error naming the field.
std::unique_ptr<Task> make_task_from_spec(const nlohmann::json& spec);
//! Ids of every task file in assets/tasks/.
std::vector<std::string> task_ids();

//! Heading (rad) of a body's x axis about the world vertical.
double block_yaw(const Eigen::Quaterniond& q);
//! yaw in [-pi/4, pi/4]: a cube looks the same after a quarter turn.
double quarter_turn_wrap(double yaw);

}  // namespace gptpolicy::sim
