// The simulator's own check of the joint reference it is about to send, independent of the
// planner: velocity and acceleration by finite differences of the stream at its tick.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/motion/time_scaling.hpp"

namespace gptpolicy::sim {

//! Relative slack over the profile's limits. Velocities of the stream never exceed the plan's
//! (averages of its slopes); accelerations are second differences of a piecewise-linear
//! reference, which the planner times on its own samples, so they get 5 % over the knot
//! allowance of check_stream.
struct StreamTolerance {
  double velocity = 1e-6;
  double acceleration = 0.05;
};

//! The first place where a stream exceeds a limit.
struct StreamViolation {
  std::string quantity;  //!< "velocity" or "acceleration"
  int sample = 0;        //!< index in the stream (velocity: between sample and sample + 1)
  int joint = 0;
  double value = 0.0;  //!< |finite difference|, rad/s or rad/s^2
  double limit = 0.0;  //!< the profile's limit, without the tolerance
  std::string message() const;
};

//! Checks references sent every period_s (tick k at k * period_s), the arm at rest on the first
//! sample before the stream and on the last after it: v_k = (q[k+1] - q[k]) / T against
//! v_max (1 + tol) and a_k = (q[k+1] - 2 q[k] + q[k-1]) / T^2 against a_max A_k (1 + tol).
//! knots are the plan's sample times: a linear reference changes its velocity at a knot by at
//! most a_max times the mean spacing of the samples around it (the planner's sample-level rule),
//! and a second difference sees that whole change within one tick, so A_k is the sum over the
//! knots strictly inside (t_k-1, t_k+1) of their mean spacing in ticks, at least 1. Without knots A_k = 1.
std::optional<StreamViolation> check_stream(const std::vector<Eigen::VectorXd>& stream,
                                            double period_s, const motion::JointRateLimits& limits,
                                            StreamTolerance tolerance = {},
                                            const std::vector<double>& knots = {});

//! The references of one arm at every tick of period_s from 0 to end_s (the plan's samples
//! interpolated by motion::joints_at, held at the end): what execute() sends.
std::vector<Eigen::VectorXd> reference_stream(const motion::ArmPlan& arm, double period_s,
                                              double end_s);

}  // namespace gptpolicy::sim
