// What the planner needs from an embodiment profile: sampling, joint rate limits, IK tolerances
// and timing. Loaded from configs/robots/*.json by robot::load_robot_profile.
#pragma once

#include <string>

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
  //! Measured joints this far outside a limit (after a contact pushed them) still seed IK,
  //! clamped into range; farther out, the executor offers a joint-space move back inside.
  double seed_limit_tolerance_rad = 0.05;
  std::string submission;              //!< "interpolated_streaming" or "timestamped_trajectory"
  //! Largest joint change between successive IK samples (rad; 0: unbounded). Morphi Kino
  //! checks 0.15 rad before motion; the planner first bisects a segment where it is exceeded.
  double max_joint_step_rad = 0.0;
  //! Longest reference a plan may have (s; 0: unbounded). Morphi Kino caps it at 30 s.
  double max_reference_duration_s = 0.0;
  //! Longest playback of a reference on the robot, hold and settling included (s; 0: none).
  double max_playback_s = 0.0;
};

}  // namespace gptpolicy::motion
