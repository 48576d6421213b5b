// `gptpolicy check --robot-url URL` (issue 18): what a robot server must get right before
// anything moves, read without moving it: the protocol and the profile, the joints inside their
// limits, the TCP and the arm bases where the profile's model puts them (the calibration), and
// every camera streaming fresh, plausible images with a plausible camera model.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/bridge/remote_robot.hpp"

namespace gptpolicy::robot::bridge {

struct PreflightCheck {
  std::string name;  //!< "profile", "joint_limits", "tcp_calibration", "camera:top", ...
  bool ok = false;
  std::string detail;
};

struct PreflightReport {
  std::vector<PreflightCheck> checks;
  bool ok() const;
  nlohmann::json to_json() const;
};

struct PreflightLimits {
  double tcp_tolerance_m = 0.002;      //!< measured TCP against FK of the measured joints
  double tcp_tolerance_rad = 0.01;
  double mount_tolerance_m = 0.002;    //!< fixed arms: bases against the profile's mounts
  double min_contrast = 2.0;           //!< a blank or covered camera is refused
  int captures = 2;                    //!< frames per camera (their capture times must advance)
};

//! Runs every check on a connected robot; only measure and capture requests are sent. Never
//! throws for what the server answers: a failed request is a failed check.
PreflightReport preflight(RemoteRobot& robot, const PreflightLimits& limits = {});

}  // namespace gptpolicy::robot::bridge
