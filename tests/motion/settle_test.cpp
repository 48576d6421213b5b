#include "gptpolicy/motion/settle.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/motion/robot_profile.hpp"

namespace gptpolicy::motion {
namespace {

const Eigen::VectorXd kTarget = Eigen::VectorXd::Constant(6, 0.5);

SettleRules yam() { return load_robot_profile("yam").settling; }
SettleRules arx() { return load_robot_profile("arx_x5").settling; }

TEST(Settle, SpanRuleNeedsTheWindowAndTenSamples) {
  SettleDetector d(yam(), kTarget);
  const Eigen::VectorXd still = kTarget.array() + 0.01;  // within 0.03 rad, not moving
  double t = 0.0;
  int n = 0;
  while (!d.add(t, still, Eigen::VectorXd::Zero(6))) {
    t += 0.01;
    ++n;
  }
  EXPECT_TRUE(d.report().settled);
  EXPECT_GE(d.report().window_s, 0.3 - 1e-12);
  EXPECT_GE(d.report().samples, 10);
  EXPECT_NEAR(t, 0.3, 1e-9);
  EXPECT_NEAR(d.report().max_joint_residual_rad, 0.01, 1e-12);
}

TEST(Settle, DriftOverTheSpanOrOutsideToleranceDoesNotSettle) {
  SettleDetector drifting(yam(), kTarget);
  double t = 0.0;
  // 0.02 rad/s drift: span over 0.3 s is 0.006 rad > 0.002 rad.
  while (!drifting.add(t, (kTarget.array() + 0.02 * t - 0.02).matrix(), Eigen::VectorXd::Zero(6)))
    t += 0.01;
  EXPECT_FALSE(drifting.report().settled);
  EXPECT_TRUE(drifting.report().timed_out);
  EXPECT_NEAR(drifting.report().elapsed_s, 3.0, 0.011);

  SettleDetector off(yam(), kTarget);
  t = 0.0;
  while (!off.add(t, (kTarget.array() + 0.05).matrix(), Eigen::VectorXd::Zero(6))) t += 0.01;
  EXPECT_FALSE(off.report().settled);
}

TEST(Settle, SpeedRuleCountsConsecutiveSlowSamples) {
  SettleDetector d(arx(), kTarget);
  double t = 0.0;
  int k = 0;
  // Fast for 5 samples, then slow: settles after 10 slow samples in a row.
  while (!d.add(t, kTarget, Eigen::VectorXd::Constant(6, k < 5 ? 0.2 : 0.01))) {
    t += 0.01;
    ++k;
  }
  EXPECT_TRUE(d.report().settled);
  EXPECT_EQ(k, 14);
  EXPECT_EQ(d.report().samples, 10);
  EXPECT_EQ(d.report().method, "speed");
}

TEST(Settle, RepeatedTimestampsAreNotDistinctSamples) {
  SettleDetector d(arx(), kTarget);
  for (int i = 0; i < 50; ++i) EXPECT_FALSE(d.add(1.0, kTarget, Eigen::VectorXd::Zero(6)));
  EXPECT_FALSE(d.decided());
}

}  // namespace
}  // namespace gptpolicy::motion
