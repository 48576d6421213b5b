// An embodiment profile (configs/robots/*.json): kinematic model, motion limits, settling rules,
// the mounting of the arms, the simulator's arm template and the grippers. A profile may
// "extend" another and override only some values (JSON merge patch, RFC 7386).
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"
#include "gptpolicy/motion/motion_settings.hpp"
#include "gptpolicy/motion/settle.hpp"
#include "gptpolicy/perception/camera_calibration.hpp"
#include "gptpolicy/safety/safety_settings.hpp"

namespace gptpolicy::robot {

struct ArmMount {
  std::string name;  //!< "left" / "right"
  //! Fixed arms: the mount. On a mobile body: the mount at the body's home joints (the arm's
  //! base moves with the body; MobileBody::mount gives it at any body joints).
  geometry::Pose base_in_world;
  std::string base_link;  //!< on a mobile body: the URDF link of this arm's base
};

//! One joint of a mobile body (issue 14), in URDF order: base_x, base_y, base_yaw (planar
//! base), waist, head_pan, head_tilt. The URDF and the MJCF name it the same.
struct BodyJoint {
  std::string name;
  double lower = 0.0, upper = 0.0;  //!< from the URDF (base_yaw: continuous, -pi..pi)
  double speed = 0.0;               //!< planning limit, m/s or rad/s (profile "body.speeds")
  double home = 0.0;
  bool continuous = false;
};

//! The mobile body of an embodiment (profile section "body"): its joints, its MJCF template
//! (arms are inserted at its marker, inside attach_link's body), the chains from the world to
//! each arm's base, and the base's footprint for collision checks of base motion.
struct MobileBody {
  std::filesystem::path mjcf;
  std::string attach_link;  //!< URDF link (MJCF body) the arms hang from
  std::vector<BodyJoint> joints;
  //! Per arm slot: the chain world -> that arm's base link, and the body joint of each of its
  //! joints (index into joints).
  std::vector<kinematics::ArmModel> mount_chains;
  std::vector<std::vector<int>> mount_joints;
  std::vector<geometry::Pose> mount_in_attach;  //!< per arm slot: its base in attach_link
  Eigen::Vector2d base_half_extents = Eigen::Vector2d::Zero();  //!< footprint box (m)
  double base_height_m = 0.0;  //!< the footprint meets obstacles below this height
  double max_base_translation_m = 0.0;  //!< per move_base call
  double max_base_rotation_rad = 0.0;   //!< per move_base call
  double rate_hz = 50.0;                //!< body reference rate
  //! The robot's own torso and head as obstacles for the arms ("self_obstacles", given in the
  //! attach link's frame; stored relative to arm slot 0's base). Added to safety.obstacles.
  std::vector<safety::Obstacle> self_obstacles;

  int index(const std::string& joint) const;  //!< -1 when there is none
  Eigen::VectorXd home() const;
  //! World pose of arm slot i's base at body joints b (joints order).
  geometry::Pose mount(size_t arm, const Eigen::VectorXd& b) const;
};

struct RobotProfile {
  std::string name;
  std::filesystem::path urdf;
  std::filesystem::path mjcf;  //!< simulator arm template (empty when none)
  std::string base_link, tcp_link, flange_link;
  kinematics::ArmModel model;  //!< base -> calibrated TCP
  motion::MotionSettings motion;
  motion::SettleRules settling;
  std::optional<double> tracking_guard_rad;
  std::vector<ArmMount> arms;
  Eigen::VectorXd home_joints;
  double gripper_opening_m = 0.0;         //!< nominal opening: metres = normalized x this
  double gripper_travel_m = 0.0;          //!< simulated finger travel for a normalized 1
  double gripper_contact_margin_m = 0.0;  //!< squeeze kept past a blocked finger
  safety::SafetySettings safety;          //!< the "safety" section (defaults without one)
  //! "camera_calibration": a real robot's cameras (path relative to the profile file named);
  //! unset in the shipped profiles, whose simulator cameras are exact.
  std::optional<perception::CameraCalibration> camera_calibration;
  //! The mobile body (base, waist, head; issue 14); unset for fixed bimanual rigs.
  std::optional<MobileBody> body;
  std::string scene = "tabletop";  //!< assets/scenes/<scene>.xml, and the tasks it can run
  //! Camera names in observation order and the live image size ("cameras").
  std::vector<std::string> cameras = {"top", "left_wrist", "right_wrist"};
  int image_width = 640, image_height = 480;
  //! Embodiment tools added to the catalog (assets/tools/, "embodiment" list): move_base, ...
  std::vector<std::string> tools;
  //! Arm tools may move one arm per call (Morphi Kino); a request naming both is refused.
  bool one_arm_per_call = false;
  //! Added to the system prompt after the shared rules ("prompt_note"): what is particular to
  //! this embodiment (a mobile robot's cameras, body and frames).
  std::string prompt_note;
  nlohmann::json resolved;  //!< the merged JSON after "extends"
};

//! A profile by name (configs/robots/<name>.json) or by path to a .json file. Throws
//! std::runtime_error naming the file and the field when the profile is broken (never a raw
//! JSON exception).
RobotProfile load_robot_profile(const std::string& name_or_path);

//! A profile from its resolved JSON (RobotProfile::resolved; a robot server's welcome), as
//! load_robot_profile reads it; file names it in errors and anchors a relative calibration path.
RobotProfile parse_robot_profile(const nlohmann::json& resolved, const std::filesystem::path& file);

//! The merged JSON of a profile file after following "extends": each file is a merge patch
//! (RFC 7386) on the profile it extends: objects merge key by key, arrays and scalars replace,
//! and null removes the key (for optional keys the same as leaving them out).
nlohmann::json resolve_profile_json(const std::filesystem::path& file);

}  // namespace gptpolicy::robot
