// Scalar rest-to-rest progress profile: jerk-limited and time-optimal (the 1-DoF problem Ruckig
// solves with zero end velocity and acceleration), in closed form with seven phases.
#pragma once

#include <array>
#include <string>

#include "gptpolicy/expected.hpp"

namespace gptpolicy::motion {

struct ProfileLimits {
  double max_velocity = 1.0;
  double max_acceleration = 1.0;
  double max_jerk = 1.0;
};

struct ProfileState {
  double position = 0.0;
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

class ProgressProfile {
 public:
  //! From rest at 0 to rest at distance (negative moves the other way; 0 gives duration 0).
  //! Fails on non-finite input or a limit that is not positive.
  static Expected<ProgressProfile, std::string> rest_to_rest(double distance,
                                                             const ProfileLimits& limits);

  double duration() const { return start_time_[7]; }
  double distance() const { return distance_; }
  //! Durations of the phases: jerk up, constant acceleration, jerk down, cruise, and mirrored.
  const std::array<double, 7>& phase_durations() const { return durations_; }
  //! State at time t (clamped to [0, duration]).
  ProfileState at(double t) const;
  //! The time at which the profile reaches position x (clamped between 0 and distance).
  double time_at(double x) const;

 private:
  double distance_ = 0.0;
  double sign_ = 1.0;
  std::array<double, 7> durations_{};
  std::array<double, 7> jerks_{};
  std::array<double, 8> start_time_{};
  std::array<ProfileState, 8> start_{};  //!< state at each phase start, for positive direction
  ProfileState evaluate(int phase, double dt) const;
};

}  // namespace gptpolicy::motion
