// An embodiment profile (configs/robots/*.json): kinematic model, motion limits, settling rules
// and the mounting of the arms. A profile may "extend" another and override only some values.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"
#include "gptpolicy/kinematics/ik.hpp"
#include "gptpolicy/motion/path.hpp"
#include "gptpolicy/motion/time_scaling.hpp"

namespace gptpolicy::motion {

struct MotionSettings {
  SamplingLimits sampling;
  JointRateLimits joint_limits;
  kinematics::IkOptions ik;
  double start_delay_s = 0.1;
  double final_hold_s = 0.12;
  double time_scale_margin = 1.001;
  double progress_rise_time_s = 0.25;  //!< progress profile: time to reach cruise speed
  double progress_jerk_time_s = 0.08;  //!< ... and to reach full acceleration
  std::string submission;              //!< "interpolated_streaming" or "timestamped_trajectory"
};

//! Settling rules for measured joints after the reference ends (paper's table).
struct SettleRules {
  std::string method = "span";  //!< "span" (YAM) or "speed" (ARX)
  double position_tolerance_rad = 0.03;
  double min_window_s = 0.0;
  int min_samples = 10;
  double max_span_rad = 0.002;
  double max_span_rate_radps = 0.05;
  double max_speed_radps = 0.05;
  double timeout_s = 3.0;
};

struct ArmMount {
  std::string name;  //!< "left" / "right"
  geometry::Pose base_in_world;
};

struct RobotProfile {
  std::string name;
  std::filesystem::path urdf;
  std::filesystem::path mjcf;  //!< simulator arm template (empty when none)
  std::string base_link, tcp_link, flange_link;
  kinematics::ArmModel model;  //!< base -> calibrated TCP
  MotionSettings motion;
  SettleRules settling;
  std::optional<double> tracking_guard_rad;
  std::vector<ArmMount> arms;
  Eigen::VectorXd home_joints;
  double gripper_opening_m = 0.0;     //!< nominal opening: metres = normalized x this
  double gripper_travel_m = 0.0;      //!< simulated finger travel for a normalized 1
  double gripper_contact_margin_m = 0.0;  //!< squeeze kept past a blocked finger
  nlohmann::json resolved;  //!< the merged JSON after "extends"
};

//! A profile by name (configs/robots/<name>.json) or by path to a .json file. Throws
//! std::runtime_error naming the file and the field when the profile is broken.
RobotProfile load_robot_profile(const std::string& name_or_path);

//! The merged JSON of a profile file after following "extends" (for inspection and tests).
nlohmann::json resolve_profile_json(const std::filesystem::path& file);

}  // namespace gptpolicy::motion
