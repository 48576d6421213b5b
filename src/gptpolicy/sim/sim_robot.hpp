// The MuJoCo backend of robot::Robot: two arms of an embodiment on the tabletop (or on a mobile
// body in a room, issue 14), servoed like the real rigs (100 Hz streaming for YAM, timestamped
// trajectories for ARX, 10 Hz streaming with a final-hold arrival test for Kino), with gravity
// compensation, settling detection, gripper contact handling and headless cameras. A MuJoCo error
// or physics warning and an operator interrupt end a command as a robot::Fault.
#pragma once

#include <mujoco/mujoco.h>

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/robot/robot.hpp"
#include "gptpolicy/sim/renderer.hpp"
#include "gptpolicy/sim/scene.hpp"
#include "gptpolicy/sim/scene_actor.hpp"
#include "gptpolicy/sim/simulator_error.hpp"
#include "gptpolicy/sim/stream_check.hpp"

namespace gptpolicy::sim {

struct SimOptions {
  int image_width = 0;   //!< 0: the profile's camera size
  int image_height = 0;
  bool cameras = true;  //!< false: no renderer (physics-only tests and benchmarks)
};

//! Privileged simulator truth for task checkers and scripted policies; never shown to models.
struct BodyTruth {
  std::string name;
  geometry::Pose pose;  //!< in the world
};

class SimRobot : public robot::Robot {
 public:
  //! objects_xml: MJCF bodies inserted into the worldbody (a task's objects). Throws
  //! std::runtime_error (MuJoCo's message for a scene that does not compile), leaking nothing.
  SimRobot(robot::RobotProfile profile, const std::string& objects_xml, SimOptions options = {});
  ~SimRobot() override;

  // execute() and set_gripper() return a Fault for a MuJoCo error or physics warning
  // (simulator_error, simulator_warning) and for an operator interrupt (interrupted). The other
  // operations that step the physics (hold, step, reset, ...) throw SimulatorError instead.
  // After either, the state is the last good one, at rest, the references at the arms.

  const robot::RobotProfile& profile() const override { return profile_; }
  const std::vector<std::string>& arm_names() const override { return names_; }
  double now() const override { return data_->time; }
  std::vector<robot::ArmMeasurement> measure() override;
  std::vector<robot::CameraFrame> capture() override;
  Expected<robot::ExecutionReport, robot::Fault> execute(const motion::Plan& plan) override;
  Expected<robot::GripperReport, robot::Fault> set_gripper(
      const std::vector<std::optional<double>>& openings) override;
  void hold(double seconds) override;
  void stop() override;
  void set_safety_monitor(safety::RuntimeMonitor* monitor) override { safety_monitor_ = monitor; }
  //! false: the monitor only counts (observe) during executions and never stops them; for the
  //! test-only switch that shows what the protection prevents.
  void set_safety_interventions(bool on) { safety_interventions_ = on; }
  //! The scene actor's hand is inside the shared workspace (false without an actor).
  bool human_in_workspace() const override { return actor_ && actor_->in_workspace(); }
  std::vector<geometry::Pose> arm_mounts() const override;
  std::optional<robot::BodyMeasurement> measure_body() override;
  Expected<robot::BodyExecution, robot::Fault> move_body(
      const std::vector<Eigen::VectorXd>& references, double rate_hz) override;
  //! Places the mobile body at joints (and its references there), for set-up and task resets.
  void set_body_joints(const Eigen::VectorXd& b);
  //! The image size the cameras render at.
  int image_width() const { return width_; }
  int image_height() const { return height_; }
  bool supports_simulator_depth() const override { return renderer_ != nullptr; }
  bool set_simulator_depth(bool on) override {
    if (on && !renderer_) return false;
    depth_ = on;
    return true;
  }
  //! The interactive task's simulated human (not owned), stepped after every physics step;
  //! nullptr removes it. reset() removes it.
  void set_scene_actor(SceneActor* actor) { actor_ = actor; }
  SceneActor* scene_actor() const { return actor_; }
  //! MuJoCo contacts now between a geom of one arm's bodies and a geom of another arm's.
  int arm_arm_contacts() const;

  // Simulator-only access (tasks, scripted oracles, tests).
  const mjModel* model() const { return model_->get(); }
  mjData* data() { return data_.get(); }
  //! Back to the initial state: arms at home, grippers open, time 0, the model's weld and
  //! contact switches as compiled.
  void reset();
  //! Places an arm at joints (and its reference there), for test set-up and task resets.
  void set_arm_joints(int arm, const Eigen::VectorXd& q);
  //! Sets a free body's world pose (object resets).
  void set_body_pose(const std::string& body, const geometry::Pose& pose);
  BodyTruth body(const std::string& name) const;
  //! Names of bodies in contact with the given body.
  std::vector<std::string> contacts_of(const std::string& body) const;
  //! Physics steps with the current references.
  void step(int steps);
  double timestep() const { return model_->get()->opt.timestep; }
  //! Calls observer every period_s of simulated time, during any motion (video, benchmarks);
  //! period_s <= 0 removes it.
  void set_observer(double period_s, std::function<void(SimRobot&)> observer);
  std::uint64_t steps_taken() const { return steps_; }
  //! A task's monitor, called after every physics step of the episode, for checks on what
  //! happened during it (a plug pulled out before it was reinserted), not only on the final
  //! scene; nullptr removes it. reset() removes it and clears the marks.
  void set_task_monitor(std::function<void(SimRobot&)> monitor) { monitor_ = std::move(monitor); }
  //! Per-episode scratch of the task's monitor (name -> value), privileged like body().
  std::map<std::string, double>& task_marks() { return marks_; }
  const std::map<std::string, double>& task_marks() const { return marks_; }
  //! The joint reference the arm's servo follows now (the streamed or held target), for
  //! recordings of demonstrations; read-only.
  Eigen::VectorXd joint_target(int arm) const;

 private:
  safety::RuntimeMonitor* safety_monitor_ = nullptr;  //!< run-time protection (issue 16), not owned
  SceneActor* actor_ = nullptr;                       //!< the simulated human (issue 13), not owned
  bool safety_interventions_ = true;
  bool depth_ = false;      //!< capture() also reads the depth buffer
  bool executing_ = false;  //!< inside execute(): the monitor checks, else it observes
  std::optional<safety::Intervention> safety_stop_;  //!< set by a tick during execute()
  std::vector<int> arm_of_body_;  //!< per body: the arm slot whose subtree holds it, or -1
  //! The references of every arm at each control tick of the current execution, for the
  //! retreat after a safety stop (back along the way the arms came, which was apart).
  std::vector<std::vector<Eigen::VectorXd>> sent_;
  struct Arm {
    std::string name;
    std::vector<int> qpos, dof, actuator;
    int finger_qpos = -1, finger_dof = -1, gripper_actuator = -1, tcp_site = -1;
    int base_body = -1;            //!< "<arm>_base": its world pose is the arm's base frame
    Eigen::VectorXd target;        //!< last submitted joint reference (held when idle)
    double gripper_command = 1.0;  //!< normalized
    double gripper_reference = 1.0;
    bool gripper_contact = false;
  };
  //! The mobile body's joints (profile body order) and their references; empty without one.
  struct Body {
    std::vector<int> qpos, dof, actuator;
    Eigen::VectorXd target;
  } body_;
  int width_ = 0, height_ = 0;
  robot::RobotProfile profile_;
  SimOptions options_;
  std::shared_ptr<SimModel> model_;
  std::unique_ptr<mjData, void (*)(mjData*)> data_{nullptr, mj_deleteData};
  std::vector<double> good_qpos_, good_act_;  //!< the state before the current physics step
  //! The model's switches as compiled (welds, geom contacts and groups), restored by reset().
  std::vector<mjtByte> initial_eq_active_;
  std::vector<int> initial_contype_, initial_conaffinity_, initial_group_;
  double good_time_ = 0.0;
  std::vector<Arm> arms_;
  std::vector<std::string> names_;
  std::vector<std::pair<std::string, int>> cameras_;
  std::unique_ptr<Renderer> renderer_;
  std::uint64_t steps_ = 0;
  double observer_period_ = 0.0;
  double observer_next_ = 0.0;
  std::function<void(SimRobot&)> observer_;
  std::function<void(SimRobot&)> monitor_;
  std::map<std::string, double> marks_;

  void apply_references();
  void physics_step();
  //! One control tick for the monitor: check (during execute) or observe.
  void safety_tick();
  //! The plan was cut short by the monitor: stop, hold briefly, report where the arms are.
  robot::ExecutionReport safety_hold(const motion::Plan& plan, robot::ExecutionReport report,
                                     const std::vector<double>& max_error);
  robot::ArmExecution arm_execution(size_t i, const motion::Plan& plan, double max_error) const;
  void recover();
  //! The plan checked again; the streams each moving arm will receive, per arm slot.
  std::optional<robot::Fault> check_plan(const motion::Plan& plan,
                                         std::vector<std::vector<Eigen::VectorXd>>& streams) const;
  Expected<robot::ExecutionReport, robot::Fault> run_plan(
      const motion::Plan& plan, const std::vector<std::vector<Eigen::VectorXd>>& streams);
  Expected<robot::GripperReport, robot::Fault> run_gripper(
      const std::vector<std::optional<double>>& openings);
  //! Stops on an operator interrupt and lets the servos brake the arms to rest.
  robot::Fault halt_on_interrupt();
  int steps_per_tick() const;
  Eigen::VectorXd joints(const Arm& a) const;
  Eigen::VectorXd velocities(const Arm& a) const;
  geometry::Pose tcp_in_base(const Arm& a) const;
  geometry::Pose base_pose(const Arm& a) const;
  Eigen::VectorXd body_joints() const;
  Expected<robot::BodyExecution, robot::Fault> run_body(
      const std::vector<Eigen::VectorXd>& references, double rate_hz);
  double finger(const Arm& a) const;
};

}  // namespace gptpolicy::sim
