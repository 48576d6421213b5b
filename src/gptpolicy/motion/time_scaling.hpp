// Time scaling of timed joint samples by finite differences (paper Appendix, Eq. time scaling):
// alpha0 = max{1, r_v, sqrt(r_a), cbrt(r_j)}, alpha = 1.001 alpha0 when alpha0 > 1.
#pragma once

#include <vector>

#include <Eigen/Core>

namespace gptpolicy::motion {

struct JointRateLimits {
  Eigen::VectorXd velocity;      //!< rad/s per joint
  Eigen::VectorXd acceleration;  //!< rad/s^2
  Eigen::VectorXd jerk;          //!< rad/s^3
};

//! Largest |derivative| / limit over all samples and joints.
struct DerivativeRatios {
  double velocity = 0.0;
  double acceleration = 0.0;
  double jerk = 0.0;
};

//! Successive finite differences of (t_k, q_k): velocities between samples, accelerations
//! between velocity midpoints, jerks between acceleration midpoints.
DerivativeRatios derivative_ratios(const std::vector<double>& t,
                                   const std::vector<Eigen::VectorXd>& q,
                                   const JointRateLimits& limits);

//! The stretch factor alpha applied to every time stamp (1 when within limits).
double stretch_factor(const DerivativeRatios& r, double margin = 1.001);

}  // namespace gptpolicy::motion
