#include "gptpolicy/motion/time_scaling.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::motion {
namespace {

JointRateLimits limits(double v, double a, double j) {
  return {Eigen::VectorXd::Constant(1, v), Eigen::VectorXd::Constant(1, a),
          Eigen::VectorXd::Constant(1, j)};
}

TEST(TimeScaling, FiniteDifferencesOfAKnownCubic) {
  // q = t^3 sampled at 0.01 s: jerk 6 everywhere; velocity and acceleration grow with t.
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q;
  for (int k = 0; k <= 100; ++k) {
    t.push_back(k * 0.01);
    q.push_back(Eigen::VectorXd::Constant(1, std::pow(k * 0.01, 3)));
  }
  const auto r = derivative_ratios(t, q, limits(1, 1, 1));
  EXPECT_NEAR(r.jerk, 6.0, 1e-6);
  EXPECT_NEAR(r.velocity, 3 * 0.995 * 0.995 + 0.01 * 0.01 / 4, 1e-9);
  EXPECT_NEAR(r.acceleration, 6 * 0.99, 1e-6);
}

TEST(TimeScaling, StretchFactorFollowsThePaperRule) {
  EXPECT_EQ(stretch_factor({0.5, 0.9, 0.99}), 1.0);
  EXPECT_DOUBLE_EQ(stretch_factor({2.0, 1.0, 1.0}), 1.001 * 2.0);
  EXPECT_DOUBLE_EQ(stretch_factor({1.0, 9.0, 1.0}), 1.001 * 3.0);
  EXPECT_DOUBLE_EQ(stretch_factor({1.0, 1.0, 27.0}), 1.001 * 3.0);
}

TEST(TimeScaling, StretchingTimesDividesRatiosByAlphaPowers) {
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q;
  for (int k = 0; k <= 50; ++k) {
    t.push_back(0.02 * k + 0.001 * (k % 3));
    q.push_back(Eigen::VectorXd::Constant(1, std::sin(0.3 * k)));
  }
  const auto lim = limits(0.5, 0.5, 0.5);
  const auto r = derivative_ratios(t, q, lim);
  const double alpha = stretch_factor(r);
  ASSERT_GT(alpha, 1.0);
  for (double& x : t) x *= alpha;
  const auto s = derivative_ratios(t, q, lim);
  EXPECT_NEAR(s.velocity, r.velocity / alpha, 1e-9);
  EXPECT_NEAR(s.acceleration, r.acceleration / (alpha * alpha), 1e-9);
  EXPECT_NEAR(s.jerk, r.jerk / (alpha * alpha * alpha), 1e-6);
  EXPECT_LT(std::max({s.velocity, s.acceleration, s.jerk}), 1.0);
}

}  // namespace
}  // namespace gptpolicy::motion
