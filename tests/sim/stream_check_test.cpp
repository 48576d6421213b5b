#include "gptpolicy/sim/stream_check.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace gptpolicy::sim {
namespace {

constexpr double kTick = 0.01;

motion::JointRateLimits limits() {
  motion::JointRateLimits l;
  l.velocity = Eigen::Vector2d(0.6, 0.6);
  l.acceleration = Eigen::Vector2d(2.0, 2.0);
  l.jerk = Eigen::Vector2d(12.0, 12.0);
  return l;
}

// Joint 0 follows a / 2 (1 - cos(pi t / T)) over T from rest to rest, joint 1 holds: peak
// acceleration a (pi / T)^2 / 2, peak velocity a pi / (2 T), both known in closed form.
std::vector<Eigen::VectorXd> cosine_stream(double amplitude, double duration) {
  std::vector<Eigen::VectorXd> out;
  const int n = static_cast<int>(std::lround(duration / kTick));
  for (int k = 0; k <= n; ++k)
    out.push_back(
        Eigen::Vector2d(amplitude / 2 * (1 - std::cos(M_PI * k * kTick / duration)), 0.3));
  return out;
}

double peak_acceleration(double amplitude, double duration) {
  return amplitude / 2 * std::pow(M_PI / duration, 2);
}

TEST(StreamCheck, ASmoothStreamWithinTheLimitsPasses) {
  ASSERT_LT(peak_acceleration(0.2, 0.75), 2.0);
  EXPECT_FALSE(check_stream(cosine_stream(0.2, 0.75), kTick, limits()));
}

TEST(StreamCheck, TenPercentOverTheAccelerationLimitIsRefusedAtTheRightJoint) {
  // Velocity stays within its limit: only the acceleration check can refuse it.
  const double duration = M_PI * std::sqrt(0.2 / (2 * 2.2));
  ASSERT_NEAR(peak_acceleration(0.2, duration), 2.2, 1e-12);
  ASSERT_LT(0.2 * M_PI / (2 * duration), 0.6);
  const auto v = check_stream(cosine_stream(0.2, duration), kTick, limits());
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "acceleration");
  EXPECT_EQ(v->joint, 0);
  EXPECT_GT(v->value, 2.0 * 1.05);
  EXPECT_DOUBLE_EQ(v->limit, 2.0);
  EXPECT_NE(v->message().find("acceleration"), std::string::npos);
}

TEST(StreamCheck, TheToleranceIsFivePercentOfTheAccelerationLimit) {
  // A velocity step from rest: a = dv / T on the first tick, the rest is constant velocity.
  auto step_stream = [](double a) {
    std::vector<Eigen::VectorXd> s;
    for (int k = 0; k < 20; ++k) s.push_back(Eigen::Vector2d(a * kTick * kTick * k, 0.0));
    for (int k = 0; k < 20; ++k) s.push_back(s.back());  // and a step back to rest
    return s;
  };
  EXPECT_FALSE(check_stream(step_stream(2.0 * 1.04), kTick, limits()));
  const auto v = check_stream(step_stream(2.0 * 1.06), kTick, limits());
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "acceleration");
  EXPECT_EQ(v->sample, 0);  // the jump from rest at the first reference
}

TEST(StreamCheck, AStreamThatStartsMovingIsRefusedAtItsFirstTick) {
  // Constant 0.5 rad/s from the first sample: within the velocity limit, but the arm was at rest.
  std::vector<Eigen::VectorXd> s;
  for (int k = 0; k < 50; ++k) s.push_back(Eigen::Vector2d(0.5 * kTick * k, 0.0));
  const auto v = check_stream(s, kTick, limits());
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "acceleration");
  EXPECT_EQ(v->sample, 0);
  EXPECT_NEAR(v->value, 50.0, 1e-9);
}

TEST(StreamCheck, AStreamThatStopsDeadIsRefusedAtItsLastTick) {
  std::vector<Eigen::VectorXd> s = cosine_stream(0.2, 0.75);
  s.resize(s.size() / 2);  // cut at peak velocity: the hold after it stops in one tick
  const auto v = check_stream(s, kTick, limits());
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "acceleration");
  EXPECT_EQ(v->sample, static_cast<int>(s.size()) - 1);
}

TEST(StreamCheck, VelocityOverTheLimitIsRefusedAtTheRightJoint) {
  // Amplitude 1 over 2.5 s: peak velocity pi / 5 = 0.63 rad/s, peak acceleration 0.79 rad/s^2.
  std::vector<Eigen::VectorXd> s = cosine_stream(1.0, 2.5);
  for (auto& q : s) q = Eigen::Vector2d(0.3, q[0]);
  const auto v = check_stream(s, kTick, limits());
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "velocity");
  EXPECT_EQ(v->joint, 1);
  EXPECT_GT(v->value, 0.6);
  EXPECT_LT(v->value, M_PI / 5 + 1e-9);
}

TEST(StreamCheck, NonFiniteReferencesAreRefused) {
  std::vector<Eigen::VectorXd> s = cosine_stream(0.2, 0.75);
  s[30][0] = NAN;
  EXPECT_TRUE(check_stream(s, kTick, limits()));
  s[30][0] = INFINITY;
  EXPECT_TRUE(check_stream(s, kTick, limits()));
}

TEST(StreamCheck, AKnotOfWidelySpacedSamplesMayTurnTheVelocityWithinItsAllowance) {
  // Samples 0.16 s apart (16 ticks), linear between them: the velocity changes by dv at the
  // knot at 0.16 s, seen by one second difference as dv / T. The planner's sample-level rule
  // allows dv up to a_max x 0.16 s, i.e. 16 x a_max on the stream, and no more.
  motion::ArmPlan plan;
  plan.times = {0.0, 0.16, 0.32};
  auto run = [&](double dv) {
    plan.joints = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.0, 0.0),
                   Eigen::Vector2d(dv * 0.16, 0.0)};
    return check_stream(reference_stream(plan, kTick, 0.32), kTick, limits(), {}, plan.times);
  };
  // Within the allowance (also the end's stop, whose knot has the same spacing): accepted;
  // without the knots the same stream is refused.
  EXPECT_FALSE(run(2.0 * 0.16 * 0.9));
  plan.joints = {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(0.0, 0.0),
                 Eigen::Vector2d(2.0 * 0.16 * 0.9 * 0.16, 0.0)};
  EXPECT_TRUE(check_stream(reference_stream(plan, kTick, 0.32), kTick, limits()));
  // Over it: refused, and the limit named is the allowed one.
  const auto v = run(2.0 * 0.16 * 1.2);
  ASSERT_TRUE(v);
  EXPECT_EQ(v->quantity, "acceleration");
  EXPECT_NEAR(v->limit, 2.0 * 16.0, 1e-6);
}

TEST(ReferenceStream, SamplesThePlanAtEveryTickAndHoldsItsEnd) {
  motion::ArmPlan p;
  p.arm = "right";
  p.moves = true;
  p.times = {0.0, 0.025, 0.05};
  p.joints = {Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(0.1, 1.0), Eigen::Vector2d(0.1, 0.5)};
  const auto s = reference_stream(p, kTick, 0.08);
  ASSERT_EQ(s.size(), 9u);  // ticks 0 .. 8
  const double expected0[] = {0.0, 0.04, 0.08, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1};
  const double expected1[] = {1.0, 1.0, 1.0, 0.9, 0.7, 0.5, 0.5, 0.5, 0.5};
  for (size_t k = 0; k < s.size(); ++k) {
    EXPECT_NEAR(s[k][0], expected0[k], 1e-12) << k;
    EXPECT_NEAR(s[k][1], expected1[k], 1e-12) << k;
  }
}

}  // namespace
}  // namespace gptpolicy::sim
