// Joint-space motion of a mobile body (issue 14): the planar base, the waist and the head move
// from where they are to a target along one minimum-jerk profile, synchronized to the slowest
// joint at its speed limit, sampled at the body's reference rate. Nothing is sent from here.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace gptpolicy::motion {

struct BodyPlan {
  double rate_hz = 50.0;
  //! Body joint references per tick, samples[0] the start, the last the target.
  std::vector<Eigen::VectorXd> samples;
  double duration_s = 0.0;
  int limiting_joint = -1;  //!< the joint whose speed sets the duration (-1: nothing moves)
};

//! Minimum-jerk (quintic) plan from start to target; speeds per joint (units/s, > 0). The peak
//! speed of a quintic is 1.875 x the mean, so T = max_i 1.875 |d_i| / v_i. An empty move gives
//! one sample.
BodyPlan plan_body_motion(const Eigen::VectorXd& start, const Eigen::VectorXd& target,
                          const Eigen::VectorXd& speeds, double rate_hz);

//! Largest |d/dt| of each joint over the samples by finite differences, for checks.
Eigen::VectorXd body_plan_peak_speeds(const BodyPlan& plan);

}  // namespace gptpolicy::motion
