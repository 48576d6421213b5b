// Cartesian path sampling (paper Eq. 2): linear position and SLERP between successive targets.
#pragma once

#include <vector>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::motion {

struct SamplingLimits {
  double translation_step_m = 0.005;
  double rotation_step_rad = 0.035;
  double linear_speed_mps = 0.08;
  double angular_speed_radps = 0.5;
  double rate_hz = 100.0;
};

//! Samples for one segment: max of the geometric count (steps) and the temporal count (speed at
//! the trajectory rate). 0 when the poses coincide.
int segment_sample_count(const geometry::Pose& from, const geometry::Pose& to,
                         const SamplingLimits& limits);

//! Shortest time the segment may take at the TCP speeds (s).
double segment_min_duration(const geometry::Pose& from, const geometry::Pose& to,
                            const SamplingLimits& limits);

//! The n poses at progress s = k / n, k = 1..n (the start itself is not repeated).
std::vector<geometry::Pose> sample_segment(const geometry::Pose& from, const geometry::Pose& to,
                                           int n);

}  // namespace gptpolicy::motion
