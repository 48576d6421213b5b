#include "gptpolicy/motion/planner.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <numeric>
#include <random>

#include "gptpolicy/geometry/rpy.hpp"
#include "gptpolicy/geometry/so3.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::motion {
namespace {

const std::vector<std::string> kArms = {"left", "right"};

using robot::RobotProfile;

const RobotProfile& profile(const std::string& name) {
  static const RobotProfile yam = robot::load_robot_profile("yam");
  static const RobotProfile arx = robot::load_robot_profile("arx_x5");
  return name == "yam" ? yam : arx;
}

// Plans per robot. The full sweep (docs/motion.md) sets GPTPOLICY_RANDOM_PLANS=50000.
const int kRandomPlans = [] {
  const char* env = std::getenv("GPTPOLICY_RANDOM_PLANS");
  return env ? std::max(1, std::atoi(env)) : 2000;
}();

Planner planner_for(const RobotProfile& p) { return Planner(p.model, p.motion); }

// Largest |derivative| / (limit x allowance) over every joint and tick of the reference stream.
struct StreamPeaks {
  double velocity = 0.0, acceleration = 0.0, jerk = 0.0;
};

//! The 100 Hz reference exactly as a streaming robot receives it: the arm at rest at its start
//! for three ticks, joints_at() at every tick of the motion (what the simulator sends), then
//! the final hold; derivatives by plain finite differences at that rate.
//!
//! Discretization allowance: the reference is linear between the plan's timed samples, so its
//! velocity jumps at each sample (knot) m. The paper's rule bounds that jump by a_max times the
//! mean spacing of the samples around m, (D_m- + D_m+) / 2 (D mirrored at the two ends, where
//! the arm rests). A 100 Hz second difference sees the whole jump within one tick, so the
//! acceleration bound on the stream is a_max x sum over knots in the stencil of
//! (D_m- + D_m+) / (2 tick), at least 1; the jerk bound is (A_k + A_k+1) a_max / tick, at
//! least j_max. Velocity has no allowance: an average of the plan's velocities never exceeds
//! them. The spacings come from the plan's sample times, never from its derivative ratios.
StreamPeaks stream_peaks(const ArmPlan& arm, const JointRateLimits& lim, double rate_hz,
                         double duration_s) {
  const double tick = 1.0 / rate_hz;
  const int pad = 3;
  const int n = static_cast<int>(std::ceil(duration_s * rate_hz - 1e-9));
  std::vector<Eigen::VectorXd> q;
  std::vector<double> t;
  for (int i = -pad; i <= n + pad; ++i) {
    const double ti = i < 0    ? i * tick
                      : i <= n ? std::min(i * tick, duration_s)
                               : duration_s + (i - n) * tick;
    t.push_back(ti);
    q.push_back(joints_at(arm, ti));
  }
  const auto& k = arm.times;
  // Mean sample spacing around each knot, in ticks.
  std::vector<double> spread(k.size());
  for (size_t m = 0; m < k.size(); ++m) {
    const double before = m > 0 ? k[m] - k[m - 1] : k[1] - k[0];
    const double after = m + 1 < k.size() ? k[m + 1] - k[m] : before;
    spread[m] = 0.5 * (before + after) / tick;
  }
  auto allowance = [&](double from, double to) {  // knots inside (from, to)
    double sum = 0.0;
    for (auto it = std::upper_bound(k.begin(), k.end(), from); it != k.end() && *it < to; ++it)
      sum += spread[static_cast<size_t>(it - k.begin())];
    return std::max(1.0, sum);
  };
  const double slack = 1.0 + 1e-6;  // rounding of times and joints
  StreamPeaks out;
  for (size_t i = 0; i + 3 < q.size(); ++i) {
    const Eigen::VectorXd v0 = (q[i + 1] - q[i]) / tick, v1 = (q[i + 2] - q[i + 1]) / tick,
                          v2 = (q[i + 3] - q[i + 2]) / tick;
    const Eigen::VectorXd a0 = (v1 - v0) / tick, a1 = (v2 - v1) / tick;
    const Eigen::VectorXd j0 = (a1 - a0) / tick;
    const double acc0 = allowance(t[i] - 1e-12, t[i + 2] + 1e-12);
    const double acc1 = allowance(t[i + 1] - 1e-12, t[i + 3] + 1e-12);
    out.velocity =
        std::max(out.velocity, (v0.cwiseAbs().array() / lim.velocity.array()).maxCoeff() / slack);
    out.acceleration =
        std::max(out.acceleration,
                 (a0.cwiseAbs().array() / (acc0 * lim.acceleration.array())).maxCoeff() / slack);
    const Eigen::ArrayXd jerk_bound =
        ((acc0 + acc1) * lim.acceleration.array() / tick).max(lim.jerk.array());
    out.jerk = std::max(out.jerk, (j0.cwiseAbs().array() / jerk_bound).maxCoeff() / slack);
  }
  return out;
}

Eigen::VectorXd random_q(const kinematics::ArmModel& m, std::mt19937& rng, double margin) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.limits().lower[i] + margin,
                                                  m.limits().upper[i] - margin)(rng);
  return q;
}

geometry::Pose offset(const geometry::Pose& p, std::mt19937& rng, double dist, double angle) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d d(n(rng), n(rng), n(rng)), w(n(rng), n(rng), n(rng));
  geometry::Pose out = p;
  out.position += dist * d.normalized();
  out.orientation = (p.orientation * geometry::exp_map(angle * w.normalized())).normalized();
  return out;
}

class PlannerTest : public ::testing::TestWithParam<std::string> {};

TEST_P(PlannerTest, RandomPlansRespectLimitsKeepWaypointsAndNeverPartiallyFail) {
  const RobotProfile& prof = profile(GetParam());
  const auto& model = prof.model;
  const auto& tol = prof.motion.ik;
  const Planner planner = planner_for(prof);
  PlanScratch scratch;
  std::mt19937 rng(GetParam() == "yam" ? 101 : 202);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const int plans = kRandomPlans;
  int accepted = 0, endpoints = 0, exact = 0;
  StreamPeaks worst;
  for (int i = 0; i < plans; ++i) {
    std::vector<Eigen::VectorXd> q0 = {random_q(model, rng, 0.2), random_q(model, rng, 0.2)};
    const int n_way = 1 + static_cast<int>(u(rng) * 2.999);
    std::vector<Waypoint> way(n_way, Waypoint(2));
    for (int a = 0; a < 2; ++a) {
      geometry::Pose prev = model.fk(q0[a]);
      for (int w = 0; w < n_way; ++w) {
        if (u(rng) < 0.25) continue;  // null: hold this arm's preceding pose
        prev = offset(prev, rng, 0.002 + 0.02 * u(rng), 0.15 * u(rng));
        way[w][a] = prev;
      }
    }
    const Plan plan = planner.plan(way, q0, kArms, scratch);
    if (!plan.accepted) {
      ASSERT_TRUE(plan.rejection.has_value());
      ASSERT_TRUE(plan.arms.empty()) << "a refused plan carries no trajectory";
      ASSERT_FALSE(plan.rejection->arm.empty());
      continue;
    }
    ++accepted;
    ASSERT_EQ(plan.arms.size(), 2u);
    for (int a = 0; a < 2; ++a) {
      const ArmPlan& arm = plan.arms[a];
      bool any = false;
      for (const auto& w : way) any = any || w[a].has_value();
      ASSERT_EQ(arm.moves, any);
      if (!arm.moves) {
        ASSERT_TRUE(arm.joints.empty());
        continue;
      }
      // Limits on the stream the robot receives, recomputed here (not the planner's ratios).
      const StreamPeaks peaks = stream_peaks(arm, prof.motion.joint_limits,
                                             prof.motion.sampling.rate_hz, plan.duration_s);
      ASSERT_LE(peaks.velocity, 1.0) << "plan " << i;
      ASSERT_LE(peaks.acceleration, 1.0) << "plan " << i;
      ASSERT_LE(peaks.jerk, 1.0) << "plan " << i;
      worst.velocity = std::max(worst.velocity, peaks.velocity);
      worst.acceleration = std::max(worst.acceleration, peaks.acceleration);
      worst.jerk = std::max(worst.jerk, peaks.jerk);
      // Starts at the measured joints, times strictly ordered, samples within bounds.
      ASSERT_EQ(arm.joints.front(), q0[a]);
      ASSERT_EQ(arm.times.front(), 0.0);
      for (size_t k = 1; k < arm.times.size(); ++k) ASSERT_GT(arm.times[k], arm.times[k - 1]);
      for (const auto& q : arm.joints) ASSERT_TRUE(model.within_limits(q, 1e-12));
      // Every waypoint is preserved in order: the segment's last sample reaches it.
      ASSERT_EQ(arm.segment_end.size(), way.size());
      geometry::Pose expect = model.fk(q0[a]);
      for (size_t w = 0; w < way.size(); ++w) {
        if (way[w][a]) expect = *way[w][a];
        const auto [em, er] =
            kinematics::pose_residual(model, arm.joints[arm.segment_end[w]], expect);
        ASSERT_LE(em, tol.execution_tolerance_m);
        ASSERT_LE(er, tol.execution_tolerance_rad);
        ASSERT_NEAR(arm.times[arm.segment_end[w]],
                    std::accumulate(plan.segment_durations_s.begin(),
                                    plan.segment_durations_s.begin() + w + 1, 0.0),
                    1e-9);
      }
      // The last sample is the final waypoint itself (s = 1), solved to the numerical
      // tolerance unless a joint bound or the workspace edge holds it within Eq. 4 only.
      const auto [em, er] = kinematics::pose_residual(model, arm.joints.back(), expect);
      ASSERT_DOUBLE_EQ(em, arm.segment_error_m.back());
      endpoints += 1;
      exact += em <= tol.numerical_tolerance_m && er <= tol.numerical_tolerance_rad;
    }
  }
  EXPECT_GT(accepted, plans / 2);
  RecordProperty("worst_velocity_ratio", std::to_string(worst.velocity));
  RecordProperty("worst_acceleration_ratio", std::to_string(worst.acceleration));
  RecordProperty("worst_jerk_ratio", std::to_string(worst.jerk));
  // Measured 96-97 %: the rest end at a joint bound or the workspace edge, within Eq. 4.
  EXPECT_GE(exact, endpoints * 95 / 100) << exact << " of " << endpoints;
}

TEST_P(PlannerTest, RetimingDoesNotChangeGeometry) {
  // The same waypoints with slower joint limits: identical joint samples, longer times.
  const RobotProfile& prof = profile(GetParam());
  RobotProfile slow = prof;
  slow.motion.joint_limits.velocity *= 0.2;
  slow.motion.joint_limits.jerk *= 0.1;
  PlanScratch scratch;
  const std::vector<Eigen::VectorXd> q0 = {prof.home_joints, prof.home_joints};
  Waypoint w(2);
  w[0] = prof.model.fk(q0[0]);
  w[0]->position += Eigen::Vector3d(-0.03, 0.02, -0.05);
  w[0]->orientation = w[0]->orientation * geometry::quaternion_from_rpy(0.1, 0.0, 0.2);
  const Plan fast_plan = planner_for(prof).plan({w}, q0, kArms, scratch);
  const Plan slow_plan = planner_for(slow).plan({w}, q0, kArms, scratch);
  ASSERT_TRUE(fast_plan.accepted) << to_string(fast_plan.rejection->reason) << " "
                                  << fast_plan.rejection->message;
  ASSERT_TRUE(slow_plan.accepted);
  const auto& a = fast_plan.arms[0];
  const auto& b = slow_plan.arms[0];
  ASSERT_EQ(a.joints.size(), b.joints.size());
  for (size_t k = 0; k < a.joints.size(); ++k) ASSERT_EQ(a.joints[k], b.joints[k]);
  EXPECT_GT(slow_plan.duration_s, fast_plan.duration_s);
  EXPECT_GT(b.time_scale, a.time_scale);
}

TEST_P(PlannerTest, BimanualSegmentsEndTogether) {
  const RobotProfile& prof = profile(GetParam());
  PlanScratch scratch;
  const std::vector<Eigen::VectorXd> q0 = {prof.home_joints, prof.home_joints};
  const geometry::Pose home = prof.model.fk(prof.home_joints);
  std::vector<Waypoint> way(2, Waypoint(2));
  way[0][0] = home;
  way[0][0]->position.z() -= 0.06;  // long left move
  way[0][1] = home;
  way[0][1]->position.y() += 0.01;  // short right move
  way[1][1] = *way[0][1];
  way[1][1]->position.x() -= 0.04;  // right moves alone next
  const Plan plan = planner_for(prof).plan(way, q0, kArms, scratch);
  ASSERT_TRUE(plan.accepted) << to_string(plan.rejection->reason) << " " << plan.rejection->message;
  const auto& l = plan.arms[0];
  const auto& r = plan.arms[1];
  for (size_t s = 0; s < 2; ++s)
    EXPECT_DOUBLE_EQ(l.times[l.segment_end[s]], r.times[r.segment_end[s]]);
  EXPECT_NEAR(plan.segment_durations_s[0], l.times[l.segment_end[0]], 1e-12);
  // Left holds during segment 1: its last two samples are equal joints.
  EXPECT_EQ(l.joints[l.segment_end[1]], l.joints[l.segment_end[0]]);
  EXPECT_DOUBLE_EQ(plan.start_delay_s, 0.1);
  EXPECT_DOUBLE_EQ(plan.final_hold_s, 0.12);
}

TEST_P(PlannerTest, BadInputIsAWholeRejection) {
  const RobotProfile& prof = profile(GetParam());
  const Planner planner = planner_for(prof);
  PlanScratch scratch;
  const Eigen::VectorXd mid = 0.5 * (prof.model.limits().lower + prof.model.limits().upper);
  std::vector<Eigen::VectorXd> q0 = {mid, mid};
  Waypoint far(2);
  geometry::Pose p = prof.model.fk(mid);
  p.position = {1.5, 0.0, 0.2};
  far[1] = p;
  Plan r = planner.plan({far}, q0, kArms, scratch);
  ASSERT_FALSE(r.accepted);
  EXPECT_TRUE(r.arms.empty());
  EXPECT_EQ(r.rejection->arm, "right");
  EXPECT_EQ(r.rejection->segment, 0);
  EXPECT_GE(r.rejection->sample, 1);
  EXPECT_GT(r.rejection->residual_m, 0.0);
  EXPECT_TRUE(to_string(r.rejection->reason).rfind("ik_", 0) == 0)
      << to_string(r.rejection->reason);

  Waypoint near(2);
  near[0] = prof.model.fk(mid);
  near[0]->position.z() += 0.01;
  std::vector<Eigen::VectorXd> outside = q0;
  outside[0][1] = prof.model.limits().upper[1] + 0.2;
  EXPECT_EQ(planner.plan({near}, outside, kArms, scratch).rejection->reason,
            PlanRejectionReason::ik_seed_out_of_limits);
  std::vector<Eigen::VectorXd> nan = q0;
  nan[0][2] = NAN;
  EXPECT_EQ(planner.plan({near}, nan, kArms, scratch).rejection->reason,
            PlanRejectionReason::ik_non_finite);
  EXPECT_EQ(planner.plan({}, q0, kArms, scratch).rejection->reason,
            PlanRejectionReason::invalid_request);
  EXPECT_EQ(planner.plan({Waypoint(1)}, q0, kArms, scratch).rejection->reason,
            PlanRejectionReason::invalid_request);
}

TEST_P(PlannerTest, AnArmWithOnlyNullsGetsNoTrajectory) {
  const RobotProfile& prof = profile(GetParam());
  PlanScratch scratch;
  const Eigen::VectorXd mid = 0.5 * (prof.model.limits().lower + prof.model.limits().upper);
  Waypoint w(2);
  w[1] = prof.model.fk(mid);
  w[1]->position.x() += 0.08;
  const Plan plan = planner_for(prof).plan({w}, {mid, mid}, kArms, scratch);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  EXPECT_FALSE(plan.arms[0].moves);
  EXPECT_TRUE(plan.arms[0].joints.empty());
  EXPECT_EQ(plan.arms[1].ik_samples, 100);  // 0.08 m at 0.08 m/s and 100 Hz
  const auto stream = resample(plan.arms[1], 100.0, plan.final_hold_s);
  EXPECT_EQ(static_cast<int>(stream.size()),
            static_cast<int>(std::ceil(plan.duration_s * 100 - 1e-9)) + 1 + 12);
  EXPECT_EQ(stream.back(), plan.arms[1].joints.back());
  EXPECT_EQ(stream.front(), mid);
}

TEST_P(PlannerTest, MeasuredJointsJustPastALimitSeedIkClampedAndTheFirstSampleIsTheMeasuredStart) {
  const RobotProfile& prof = profile(GetParam());
  const auto& l = prof.model.limits();
  const double tol = prof.motion.seed_limit_tolerance_rad;
  ASSERT_GT(tol, 0.0);
  PlanScratch scratch;
  const Eigen::VectorXd mid = 0.5 * (l.lower + l.upper);
  Eigen::VectorXd inside = mid;
  inside[1] = l.upper[1] - 0.05;
  Waypoint w(2);
  w[0] = prof.model.fk(inside);
  w[0]->position.z() += 0.02;
  Eigen::VectorXd pushed = inside;
  pushed[1] = l.upper[1] + 0.6 * tol;  // as a contact leaves it
  const Plan plan = planner_for(prof).plan({w}, {pushed, mid}, kArms, scratch);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto& a = plan.arms[0];
  EXPECT_EQ(a.joints.front(), pushed);
  for (size_t k = 1; k < a.joints.size(); ++k)
    EXPECT_TRUE(prof.model.within_limits(a.joints[k], 1e-9)) << "sample " << k;
  EXPECT_LT((prof.model.fk(a.joints.back()).position - w[0]->position).norm(), 1e-3);

  pushed[1] = l.upper[1] + 2.0 * tol;  // farther: the executor's recovery, not the planner
  EXPECT_EQ(planner_for(prof).plan({w}, {pushed, mid}, kArms, scratch).rejection->reason,
            PlanRejectionReason::ik_seed_out_of_limits);
}

INSTANTIATE_TEST_SUITE_P(Robots, PlannerTest, ::testing::Values("yam", "arx_x5"));

}  // namespace
}  // namespace gptpolicy::motion
