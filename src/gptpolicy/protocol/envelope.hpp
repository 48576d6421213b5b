// The observation envelope shown to the model at every step (paper F1).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::protocol {

//! Measured state of one arm (F1 "State fields for each arm").
struct ArmState {
  std::vector<double> joint_pos;     //!< rad
  std::vector<double> joint_vel;     //!< rad/s
  std::vector<double> joint_torque;  //!< N m, includes gravity
  geometry::Pose tcp;                //!< calibrated TCP in the arm's base frame
  double gripper_m = 0.0;            //!< measured opening, metres
  double gripper_normalized = 0.0;   //!< measured opening, 0 closed .. 1 open
  double gripper_command_normalized = 0.0;
  double gripper_vel = 0.0;
  double gripper_torque = 0.0;
  std::optional<bool> gravity_compensation;
  double stamp_s = 0.0;  //!< measurement time
};

//! Metadata of one camera image sent with the observation.
struct ImageInfo {
  std::string camera;  //!< "top", "left_wrist", "right_wrist"
  std::string id;      //!< label binding the image block, e.g. "live_top"
  int width = 0;
  int height = 0;
  double capture_s = 0.0;
};

struct Observation {
  std::string instruction;
  std::vector<ImageInfo> images;
  std::vector<std::pair<std::string, ArmState>> arms;  //!< (arm name, state) in slot order
  int env_step = 0;
  std::string interface = "cartesian_tcp";
  std::optional<nlohmann::json> interfaces;       //!< per-arm interfaces, when available
  std::optional<nlohmann::json> previous_result;  //!< omitted at the first step
  //! A mobile body's measured joints {name: value} (m, rad), as extra.body; omitted otherwise.
  std::optional<nlohmann::json> body;
};

//! F1 fields of one arm, floats rounded to 1e-6.
nlohmann::json arm_state_json(const ArmState& s);

//! The F1 envelope {instruction, images, state, extra, previous_result?}, floats rounded.
nlohmann::json build_envelope(const Observation& obs);

}  // namespace gptpolicy::protocol
