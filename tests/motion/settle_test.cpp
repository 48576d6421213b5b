#include "gptpolicy/motion/settle.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::motion {
namespace {

const Eigen::VectorXd kTarget = Eigen::VectorXd::Constant(6, 0.5);

// The paper's rules (configs/robots/yam.json and arx_x5.json; tests/robot checks the files).
SettleRules yam() {
  SettleRules r;
  r.method = SettleMethod::span;
  r.position_tolerance_rad = 0.03;
  r.min_window_s = 0.3;
  r.min_samples = 10;
  r.max_span_rad = 0.002;
  r.max_span_rate_radps = 0.05;
  r.timeout_s = 3.0;
  return r;
}
SettleRules arx() {
  SettleRules r;
  r.method = SettleMethod::speed;
  r.position_tolerance_rad = 0.03;
  r.min_samples = 10;
  r.max_speed_radps = 0.05;
  r.timeout_s = 3.0;
  return r;
}

//! Feeds `still` every dt until decided; returns how many samples it took.
int samples_to_decide(SettleDetector& d, const Eigen::VectorXd& q, double dt) {
  int n = 0;
  double t = 0.0;
  while (n < 100000) {
    ++n;
    if (d.add(t, q, Eigen::VectorXd::Zero(q.size()))) break;
    t += dt;
  }
  return n;
}

TEST(Settle, SpanRuleWaitsForTheWindowWhenTenSamplesComeFirst) {
  // At 100 Hz the 0.3 s window needs 31 samples: the window decides, not the sample count.
  SettleDetector d(yam(), kTarget);
  const Eigen::VectorXd still = kTarget.array() + 0.01;  // within 0.03 rad, not moving
  EXPECT_EQ(samples_to_decide(d, still, 0.01), 31);
  EXPECT_TRUE(d.report().settled);
  EXPECT_NEAR(d.report().window_s, 0.3, 1e-9);
  EXPECT_NEAR(d.report().max_joint_residual_rad, 0.01, 1e-12);
}

TEST(Settle, SpanRuleNeedsTenSamplesWhenTheWindowIsAlreadyLongEnough) {
  // At 10 Hz the window is long enough after 4 samples (0.3 s); the 10-sample minimum alone
  // holds the decision until the 10th sample.
  SettleDetector d(yam(), kTarget);
  EXPECT_EQ(samples_to_decide(d, kTarget, 0.1), 10);
  EXPECT_TRUE(d.report().settled);
  EXPECT_EQ(d.report().samples, 10);
  // With no window at all, the 10th sample still decides, the 9th does not.
  SettleRules no_window = yam();
  no_window.min_window_s = 0.0;
  SettleDetector e(no_window, kTarget);
  double t = 0.0;
  for (int i = 1; i <= 9; ++i, t += 0.01)
    EXPECT_FALSE(e.add(t, kTarget, Eigen::VectorXd::Zero(6))) << i;
  EXPECT_TRUE(e.add(t, kTarget, Eigen::VectorXd::Zero(6)));
  EXPECT_TRUE(e.report().settled);
  EXPECT_EQ(e.report().samples, 10);
  // And the minimum follows the rule, not a constant: 4 samples when the rule says 4.
  no_window.min_samples = 4;
  SettleDetector f(no_window, kTarget);
  EXPECT_EQ(samples_to_decide(f, kTarget, 0.01), 4);
}

TEST(Settle, MethodNamesRoundTrip) {
  for (auto m : {SettleMethod::span, SettleMethod::speed})
    EXPECT_EQ(settle_method_from_string(to_string(m)), m);
  EXPECT_FALSE(settle_method_from_string("Speed").has_value());
  SettleDetector d(arx(), kTarget);
  EXPECT_EQ(d.report().to_json()["method"], "speed");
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
  EXPECT_EQ(d.report().method, SettleMethod::speed);
}

TEST(Settle, RepeatedTimestampsAreNotDistinctSamples) {
  SettleDetector d(arx(), kTarget);
  for (int i = 0; i < 50; ++i) EXPECT_FALSE(d.add(1.0, kTarget, Eigen::VectorXd::Zero(6)));
  EXPECT_FALSE(d.decided());
}

}  // namespace
}  // namespace gptpolicy::motion
