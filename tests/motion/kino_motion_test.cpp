// Morphi Kino's motion rules (issue 14): per-axis / rot6d sampling, the 0.15 rad step bound
// checked on the plan's own joint samples, the 30 s reference cap, and the final-hold arrival
// rule with its stable-miss outcome.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "gptpolicy/motion/path.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/motion/settle.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::motion {
namespace {

geometry::Pose at(double x, double y, double z,
                  const Eigen::Quaterniond& q = Eigen::Quaterniond::Identity()) {
  geometry::Pose p;
  p.position = {x, y, z};
  p.orientation = q;
  return p;
}

// The paper's Kino sampling: 0.003 m per axis, 0.02 per rot6d component, 10 Hz.
SamplingLimits kino_sampling() {
  SamplingLimits l;
  l.per_axis_rot6d = true;
  l.translation_step_m = 0.003;
  l.rotation_step_rot6d = 0.02;
  l.rate_hz = 10;
  return l;
}

TEST(KinoSampling, CountsPerAxisAndPerRot6dComponent) {
  const SamplingLimits l = kino_sampling();
  // 3 cm along x: 10 samples; the same along x and y at once is still 10 (per axis, not the
  // 42 mm Euclidean length).
  EXPECT_EQ(segment_sample_count(at(0, 0, 0), at(0.03, 0, 0), l), 10);
  EXPECT_EQ(segment_sample_count(at(0, 0, 0), at(0.03, 0.03, 0), l), 10);
  EXPECT_EQ(segment_sample_count(at(0, 0, 0), at(0.03, 0.03, 0.0301), l), 11);
  // A turn of 0.2 rad about z: the largest rot6d component change is sin(0.2) (and 1 - cos),
  // so ceil(sin(0.2) / 0.02) = 10 samples.
  const Eigen::Quaterniond turn(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const auto c0 = rot6d(Eigen::Quaterniond::Identity()), c1 = rot6d(turn);
  EXPECT_NEAR((c1 - c0).cwiseAbs().maxCoeff(), std::sin(0.2), 1e-12);
  EXPECT_EQ(segment_sample_count(at(0, 0, 0), at(0, 0, 0, turn), l),
            static_cast<int>(std::ceil(std::sin(0.2) / 0.02)));
  // One sample per tick: the segment lasts its count at 10 Hz.
  EXPECT_DOUBLE_EQ(segment_min_duration(at(0, 0, 0), at(0.03, 0.03, 0), l), 1.0);
  EXPECT_EQ(segment_sample_count(at(0, 0, 0), at(0, 0, 0), l), 0);
}

struct KinoPlanner {
  robot::RobotProfile p = robot::load_robot_profile("kino");
  PlanScratch scratch;
  Plan plan(const geometry::Pose& target, const MotionSettings* settings = nullptr) {
    Planner planner(p.model, settings ? *settings : p.motion);
    return planner.plan({{target, std::nullopt}}, {p.home_joints, p.home_joints},
                        {"left", "right"}, scratch);
  }
  geometry::Pose home() const { return p.model.fk(p.home_joints); }
};

TEST(KinoPlanning, SuccessiveSamplesStayUnderTheStepBound) {
  KinoPlanner k;
  geometry::Pose t = k.home();
  t.position += Eigen::Vector3d(0.06, 0.05, 0.04);
  const Plan plan = k.plan(t);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto& j = plan.arms[0].joints;
  double largest = 0.0;
  for (size_t s = 1; s < j.size(); ++s) largest = std::max(largest, (j[s] - j[s - 1]).cwiseAbs().maxCoeff());
  EXPECT_LT(largest, 0.15);
  EXPECT_GT(largest, 0.0);
  // The joint speeds, by finite differences on the timed samples, are within min(0.2, URDF).
  const auto& times = plan.arms[0].times;
  for (size_t s = 1; s < j.size(); ++s) {
    const double dt = times[s] - times[s - 1];
    if (dt <= 0) continue;
    ASSERT_LE(((j[s] - j[s - 1]) / dt).cwiseAbs().maxCoeff(), 0.2 * 1.0001) << s;
  }
}

// A bound one sample exceeds but its bisection keeps: accepted, with the sub-samples in the
// plan (more samples than without the bound) and every successive pair under the bound.
TEST(KinoPlanning, BisectedStepsKeepABoundOneSampleWouldBreak) {
  KinoPlanner k;
  geometry::Pose t = k.home();
  t.position += Eigen::Vector3d(0.03, 0.0, 0.02);
  MotionSettings free = k.p.motion;
  free.max_joint_step_rad = 0.0;
  const Plan plain = k.plan(t, &free);
  ASSERT_TRUE(plain.accepted);
  double largest = 0.0;
  const auto& pj = plain.arms[0].joints;
  for (size_t s = 1; s < pj.size(); ++s)
    largest = std::max(largest, (pj[s] - pj[s - 1]).cwiseAbs().maxCoeff());
  MotionSettings tight = k.p.motion;
  tight.max_joint_step_rad = 0.6 * largest;  // the largest step needs a bisection
  const Plan bisected = k.plan(t, &tight);
  ASSERT_TRUE(bisected.accepted) << bisected.rejection->message;
  const auto& bj = bisected.arms[0].joints;
  EXPECT_GT(bj.size(), pj.size());
  for (size_t s = 1; s < bj.size(); ++s)
    ASSERT_LT((bj[s] - bj[s - 1]).cwiseAbs().maxCoeff(), tight.max_joint_step_rad) << s;
  const auto& times = bisected.arms[0].times;
  for (size_t s = 1; s < times.size(); ++s) ASSERT_GT(times[s], times[s - 1]);
}

// Large turns: every sample-to-sample rot6d component change is within the 0.02 step, although
// the components move non-linearly along the SLERP (the endpoint difference alone under-counts).
TEST(KinoSampling, EverySampleOfALargeTurnIsWithinTheComponentStep) {
  const SamplingLimits l = kino_sampling();
  for (double angle : {0.5, 1.57, 2.5}) {
    const geometry::Pose a = at(0, 0, 0);
    const geometry::Pose b =
        at(0, 0, 0, Eigen::Quaterniond(Eigen::AngleAxisd(angle, Eigen::Vector3d(1, 1, 0).normalized())));
    const int n = segment_sample_count(a, b, l);
    const auto samples = sample_segment(a, b, n);
    auto prev = rot6d(a.orientation);
    for (const auto& s : samples) {
      const auto c = rot6d(s.orientation);
      ASSERT_LE((c - prev).cwiseAbs().maxCoeff(), 0.02 * (1 + 1e-6)) << angle;
      prev = c;
    }
    EXPECT_LE(n, static_cast<int>(std::ceil(angle / 0.02)));
  }
}

TEST(KinoPlanning, AStepBoundTheArmCannotKeepIsRefused) {
  KinoPlanner k;
  MotionSettings tight = k.p.motion;
  tight.max_joint_step_rad = 1e-4;  // below what one 3 mm sample needs, even bisected 8 times
  geometry::Pose t = k.home();
  t.position.x() += 0.03;
  const Plan plan = k.plan(t, &tight);
  ASSERT_FALSE(plan.accepted);
  EXPECT_EQ(plan.rejection->reason, PlanRejectionReason::joint_step);
  EXPECT_EQ(to_string(plan.rejection->reason), "joint_step");
  EXPECT_TRUE(plan.arms.empty());
}

TEST(KinoPlanning, ReferencesLongerThanThirtySecondsAreRefused) {
  KinoPlanner k;
  // 0.1 m per axis = 34 ticks at 10 Hz = 3.4 s: accepted. 0.4 m along x, 0.3 along y: 134
  // samples, then joint-rate scaling; made longer than 30 s by a slow joint cap.
  geometry::Pose t = k.home();
  t.position += Eigen::Vector3d(0.1, 0.0, 0.0);
  const Plan ok = k.plan(t);
  ASSERT_TRUE(ok.accepted) << ok.rejection->message;
  EXPECT_LE(ok.duration_s, 30.0);
  MotionSettings slow = k.p.motion;
  slow.joint_limits.velocity = Eigen::VectorXd::Constant(7, 0.005);
  const Plan capped = k.plan(t, &slow);
  ASSERT_FALSE(capped.accepted);
  EXPECT_EQ(capped.rejection->reason, PlanRejectionReason::duration_limit);
  EXPECT_NE(capped.rejection->message.find("30"), std::string::npos);
  slow.max_reference_duration_s = 0.0;  // no cap: the same request is planned, and long
  const Plan uncapped = k.plan(t, &slow);
  ASSERT_TRUE(uncapped.accepted);
  EXPECT_GT(uncapped.duration_s, 30.0);
}

SettleRules final_hold() {
  SettleRules r;
  r.method = SettleMethod::final_hold;
  r.position_tolerance_rad = 0.015;
  r.min_samples = 10;
  r.max_span_rad = 0.005;
  r.timeout_s = 1.0;
  return r;
}

TEST(FinalHoldSettle, ArrivalIsTheLastReadOfTheHold) {
  const Eigen::VectorXd target = Eigen::VectorXd::Zero(7);
  SettleDetector d(final_hold(), target);
  // Converging from 0.05 rad: decided at the tenth read, on the last one (0.005 rad off).
  for (int k = 0; k < 10; ++k) {
    const bool decided = d.add(0.1 * k, Eigen::VectorXd::Constant(7, 0.05 - 0.005 * k),
                               Eigen::VectorXd::Zero(7));
    EXPECT_EQ(decided, k == 9);
  }
  EXPECT_TRUE(d.report().settled);
  EXPECT_FALSE(d.report().target_incomplete);
  EXPECT_NEAR(d.report().max_joint_residual_rad, 0.005, 1e-12);
}

TEST(FinalHoldSettle, AStableMissIsTargetIncompleteAndADriftIsNeither) {
  const Eigen::VectorXd target = Eigen::VectorXd::Zero(7);
  SettleDetector stable(final_hold(), target);
  for (int k = 0; k < 10; ++k)
    stable.add(0.1 * k, Eigen::VectorXd::Constant(7, 0.03 + 0.0002 * k), Eigen::VectorXd::Zero(7));
  ASSERT_TRUE(stable.decided());
  EXPECT_FALSE(stable.report().settled);
  EXPECT_TRUE(stable.report().target_incomplete);
  EXPECT_LT(stable.report().span_rad, 0.005);
  SettleDetector drift(final_hold(), target);
  for (int k = 0; k < 10; ++k)
    drift.add(0.1 * k, Eigen::VectorXd::Constant(7, 0.08 - 0.004 * k), Eigen::VectorXd::Zero(7));
  ASSERT_TRUE(drift.decided());
  EXPECT_FALSE(drift.report().settled);
  EXPECT_FALSE(drift.report().target_incomplete);
  EXPECT_EQ(to_string(SettleMethod::final_hold), "final_hold");
  EXPECT_EQ(settle_method_from_string("final_hold"), SettleMethod::final_hold);
}

}  // namespace
}  // namespace gptpolicy::motion
