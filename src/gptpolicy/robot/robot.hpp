// The interface every robot backend implements (simulator, real YAM, real ARX X5): measured
// state, camera images, execution of planned trajectories, grippers, hold and stop.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/expected.hpp"
#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/motion/settle.hpp"
#include "gptpolicy/perception/camera.hpp"
#include "gptpolicy/perception/depth_image.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/safety/collision_model.hpp"
#include "gptpolicy/safety/runtime_monitor.hpp"

namespace gptpolicy::robot {

//! Measured state of one arm (the paper's F1 state fields), in the arm's base frame.
struct ArmMeasurement {
  std::string arm;
  Eigen::VectorXd joint_pos, joint_vel, joint_torque;
  geometry::Pose tcp;
  double gripper_m = 0.0;                   //!< nominal conversion of the normalized opening
  double gripper_normalized = 0.0;          //!< measured, 0 closed .. 1 open
  double gripper_command_normalized = 0.0;  //!< the active command
  double gripper_velocity = 0.0;            //!< normalized units per second
  double gripper_torque = 0.0;              //!< actuator force, N
  bool gripper_contact = false;             //!< blocked by an object at the last command
  double stamp_s = 0.0;
};

struct CameraFrame {
  std::string camera;  //!< "top", "left_wrist", "right_wrist"
  perception::Image image;
  perception::CameraModel model;  //!< intrinsics and extrinsics at capture
  //! Metric depth from the same capture, only where the backend has it and it was asked for
  //! (Robot::set_simulator_depth).
  std::optional<perception::DepthImage> depth;
  double capture_s = 0.0;
};

//! Why a backend refused or aborted a command (the arms hold afterwards).
struct Fault {
  //! invalid_trajectory, tracking_fault, invalid_command; interrupted (the operator's interrupt
  //! stopped the command: not a failure of the robot); simulator_error (a MuJoCo error),
  //! simulator_warning (MuJoCo found the physics unstable).
  std::string code;
  std::string message;
  std::string arm;
  //! The command was cut short by interrupt::request(); the arms hold where they stopped.
  bool interrupted() const { return code == "interrupted"; }
  nlohmann::json to_json() const;
};

//! Requested vs submitted vs measured endpoint and settling for one arm.
struct ArmExecution {
  std::string arm;
  bool moved = false;
  Eigen::VectorXd requested_joints;  //!< final sample of the plan
  Eigen::VectorXd submitted_joints;  //!< last reference sent
  Eigen::VectorXd measured_joints;
  geometry::Pose requested_tcp, measured_tcp;
  double max_tracking_error_rad = 0.0;
  motion::SettleReport settle;
  nlohmann::json to_json() const;
};

struct ExecutionReport {
  double started_s = 0.0;
  double finished_s = 0.0;
  std::vector<ArmExecution> arms;
  //! Set when the run-time monitor stopped the motion: the arms hold where they stopped, the
  //! rest of the plan was not sent. Not a fault: the episode goes on.
  std::optional<safety::Intervention> safety_stop;
  nlohmann::json to_json() const;
};

struct GripperExecution {
  std::string arm;
  std::optional<double> requested;  //!< normalized; nullopt kept the command
  double submitted = 0.0;           //!< reference after contact handling, normalized
  double measured = 0.0;            //!< normalized
  double residual = 0.0;            //!< requested - measured
  double torque = 0.0;
  bool contact = false;
  nlohmann::json to_json() const;
};

struct GripperReport {
  std::vector<GripperExecution> arms;
  nlohmann::json to_json() const;
};

//! Measured joints of a mobile body (issue 14), in RobotProfile::body joint order.
struct BodyMeasurement {
  Eigen::VectorXd position, velocity;  //!< m and rad; m/s and rad/s
  double stamp_s = 0.0;
};

//! Requested vs measured endpoint of a body motion.
struct BodyExecution {
  std::vector<std::string> joints;
  Eigen::VectorXd requested, measured;
  double max_tracking_error = 0.0;  //!< largest |reference - measured| (m or rad)
  bool settled = false;             //!< every joint within tolerance before the timeout
  double started_s = 0.0, finished_s = 0.0;
  nlohmann::json to_json() const;
};

//! The collision model of a profile's arms at their home mounts, with these settings (the
//! episode's safety layer and a robot server's monitor build the same one).
safety::CollisionModel build_collision_model(const RobotProfile& profile,
                                             const safety::SafetySettings& settings);

class Robot {
 public:
  virtual ~Robot() = default;
  virtual const robot::RobotProfile& profile() const = 0;
  //! Arm names in slot order ("left", "right").
  virtual const std::vector<std::string>& arm_names() const = 0;
  //! Robot clock (s). In simulation this is simulated time.
  virtual double now() const = 0;
  virtual std::vector<ArmMeasurement> measure() = 0;
  virtual std::vector<CameraFrame> capture() = 0;
  //! Executes an accepted plan; refuses (and holds) a plan that is not accepted, not finite or
  //! outside joint limits. Returns when every arm has settled or timed out, or on a fault; an
  //! interrupt::request() during the motion stops it at the next control tick (code interrupted).
  virtual Expected<ExecutionReport, Fault> execute(const motion::Plan& plan) = 0;
  //! Normalized openings per arm slot; nullopt keeps that gripper's command.
  virtual Expected<GripperReport, Fault> set_gripper(
      const std::vector<std::optional<double>>& openings) = 0;
  //! Keeps every arm at its last submitted target for a while.
  virtual void hold(double seconds) = 0;
  //! Stops motion: every reference becomes the measured position.
  virtual void stop() = 0;
  //! Run-time protection (issue 16): the backend calls monitor->check at every control tick of
  //! an execution and stops and holds on an intervention (ExecutionReport::safety_stop), and
  //! monitor->observe at the other ticks (gripper moves, holds). nullptr: no monitor. The
  //! monitor must outlive its use.
  virtual void set_safety_monitor(safety::RuntimeMonitor* monitor) = 0;
  //! A person's hand is inside the shared workspace now (issue 13): the executor refuses
  //! motion requests then (human_in_workspace) and the backend stops a motion under way. false
  //! when the backend cannot sense it.
  virtual bool human_in_workspace() const { return false; }
  //! The simulator can read a depth image with every capture (issue 17); real RGB robots cannot.
  virtual bool supports_simulator_depth() const { return false; }
  //! Turns depth capture on or off; false (and nothing changes) where it is not supported.
  virtual bool set_simulator_depth(bool on) { return !on; }
  //! World pose of each arm's base now, by arm slot. Fixed arms: the profile's mounts; on a
  //! mobile body they move with the base and the waist.
  virtual std::vector<geometry::Pose> arm_mounts() const;
  //! The mobile body's joints (profile().body); nullopt for a robot without one.
  virtual std::optional<BodyMeasurement> measure_body() { return std::nullopt; }
  //! Streams a planned body motion (motion::plan_body_motion: references per tick at its
  //! rate) and waits until the body settles (1 s at most). Refused (nothing moves) by a robot
  //! without a mobile body and for references outside the joint ranges or faster than the
  //! profile's speeds; an interrupt stops it like an arm motion.
  virtual Expected<BodyExecution, Fault> move_body(const std::vector<Eigen::VectorXd>& references,
                                                   double rate_hz);
};

}  // namespace gptpolicy::robot
