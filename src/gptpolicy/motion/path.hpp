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
  //! Morphi Kino's metric (paper, Robot Configurations): translation_step_m per axis and
  //! rotation_step_rot6d per rot6d component (the first two columns of R), one sample per
  //! reference tick; the TCP speeds are then implied (step x rate per axis) and unused.
  bool per_axis_rot6d = false;
  double rotation_step_rot6d = 0.02;
};

//! The six rot6d components of an orientation: R's first two columns.
Eigen::Matrix<double, 6, 1> rot6d(const Eigen::Quaterniond& q);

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
