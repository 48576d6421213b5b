#include "gptpolicy/kinematics/ik.hpp"

#include <random>

#include <gtest/gtest.h>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/geometry/so3.hpp"

namespace gptpolicy::kinematics {
namespace {

ArmModel load(const std::string& robot) {
  // Morphi Kino's URDF is the whole robot: the left arm's chain (the right one is the same).
  if (robot == "kino")
    return ArmModel::from_urdf_file(asset_dir() / "robots" / "kino" / "kino.urdf", "Larm00_link",
                                    "Larm08_link");
  return ArmModel::from_urdf_file(asset_dir() / "robots" / robot / (robot + ".urdf"),
                                  robot == "yam" ? "base" : "base_link", "tcp");
}

Eigen::VectorXd random_q(const ArmModel& m, std::mt19937& rng, double margin = 0.05) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.limits().lower[i] + margin,
                                                  m.limits().upper[i] - margin)(rng);
  return q;
}

class IkTest : public ::testing::TestWithParam<std::string> {};

TEST_P(IkTest, NeighbouringSeedsSolveReachableTargets) {
  const ArmModel m = load(GetParam());
  IkOptions opt;
  IkScratch scratch;
  std::mt19937 rng(31);
  std::normal_distribution<double> n(0.0, 1.0);
  int accepted = 0, converged = 0;
  const int trials = 5000;
  for (int i = 0; i < trials; ++i) {
    const Eigen::VectorXd q_true = random_q(m, rng);
    const geometry::Pose target = m.fk(q_true);
    // A neighbouring path sample: a few millimetres of joint motion away.
    Eigen::VectorXd seed = q_true;
    for (int k = 0; k < m.dof(); ++k) seed[k] += 0.01 * n(rng);
    seed = seed.cwiseMax(m.limits().lower).cwiseMin(m.limits().upper);
    const IkResult r = solve_ik(m, target, seed, opt, scratch);
    accepted += r.accepted;
    converged += r.converged;
    if (r.accepted) {
      ASSERT_LE(r.error_m, opt.execution_tolerance_m);
      ASSERT_LE(r.error_rad, opt.execution_tolerance_rad);
      ASSERT_TRUE(m.within_limits(r.q));
      const auto [em, er] = pose_residual(m, r.q, target);
      ASSERT_NEAR(em, r.error_m, 1e-12);
      ASSERT_NEAR(er, r.error_rad, 1e-9);
    }
  }
  EXPECT_GE(accepted, trials * 999 / 1000) << GetParam();
  EXPECT_GE(converged, trials * 99 / 100);
}

TEST_P(IkTest, AcceptanceIsByResidualNotByConvergence) {
  const ArmModel m = load(GetParam());
  IkOptions opt;
  opt.max_iterations = 1;  // stop early: not converged, but maybe within execution tolerance
  IkScratch scratch;
  std::mt19937 rng(5);
  int accepted_unconverged = 0;
  for (int i = 0; i < 500; ++i) {
    const Eigen::VectorXd q = random_q(m, rng);
    Eigen::VectorXd seed = q;
    seed[0] += 0.004;
    const IkResult r = solve_ik(m, m.fk(q), seed, opt, scratch);
    EXPECT_EQ(r.accepted, r.error_m <= opt.execution_tolerance_m &&
                              r.error_rad <= opt.execution_tolerance_rad);
    accepted_unconverged += r.accepted && !r.converged;
  }
  EXPECT_GT(accepted_unconverged, 0);
}

TEST_P(IkTest, FailuresCarryReasonAndBestResidual) {
  const ArmModel m = load(GetParam());
  IkScratch scratch;
  IkOptions opt;
  std::mt19937 rng(1);
  const Eigen::VectorXd home = random_q(m, rng);
  geometry::Pose far = m.fk(home);
  far.position = Eigen::Vector3d(2.0, 0.0, 0.3);
  const IkResult r = solve_ik(m, far, home, opt, scratch);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.failure, IkFailure::ik_unreachable);
  EXPECT_GT(r.error_m, 1.0);
  EXPECT_TRUE(m.within_limits(r.q));

  Eigen::VectorXd outside = home;
  outside[1] = m.limits().upper[1] + 0.5;
  EXPECT_EQ(solve_ik(m, m.fk(home), outside, opt, scratch).failure,
            IkFailure::ik_seed_out_of_limits);
  Eigen::VectorXd nan_seed = home;
  nan_seed[2] = NAN;
  EXPECT_EQ(solve_ik(m, m.fk(home), nan_seed, opt, scratch).failure, IkFailure::ik_non_finite);
  geometry::Pose nan_target = m.fk(home);
  nan_target.position.x() = NAN;
  EXPECT_EQ(solve_ik(m, nan_target, home, opt, scratch).failure, IkFailure::ik_non_finite);
}

TEST_P(IkTest, TargetsNeedingAJointBeyondItsBoundReportJointLimit) {
  // A redundant arm may reach such a target with its other joints: only the 6-joint arms.
  if (GetParam() == std::string("kino")) GTEST_SKIP() << "7 joints: the others may take over";
  const ArmModel m = load(GetParam());
  IkScratch scratch;
  IkOptions opt;
  // The shoulder (joint 2) 0.3 rad below its range, other joints mid-range: from a seed at the
  // bound, the solver is held there and reports the bound as the cause.
  Eigen::VectorXd q = 0.5 * (m.limits().lower + m.limits().upper);
  q[1] = m.limits().lower[1] - 0.3;
  const geometry::Pose target = m.fk(q);
  Eigen::VectorXd seed = q;
  seed[1] = m.limits().lower[1];
  const IkResult r = solve_ik(m, target, seed, opt, scratch);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(to_string(r.failure), "ik_joint_limit");
  EXPECT_TRUE(m.within_limits(r.q));
  EXPECT_GT(r.error_m, opt.execution_tolerance_m);
}

INSTANTIATE_TEST_SUITE_P(Robots, IkTest, ::testing::Values("yam", "arx_x5", "kino"));

// The redundant arm with the profile's null-space pull: a target reached from a seed far in the
// null space stays reachable, and the pull moves the solution towards the middle of the ranges
// without changing the pose.
TEST(Ik, RedundantArmNullSpacePullKeepsThePose) {
  const ArmModel m = load("kino");
  IkScratch scratch;
  IkOptions plain, pulled;
  pulled.null_space_gain = 0.05;
  std::mt19937 rng(8);
  double plain_dist = 0.0, pulled_dist = 0.0;
  int both = 0;
  const Eigen::VectorXd mid = 0.5 * (m.limits().lower + m.limits().upper);
  for (int i = 0; i < 300; ++i) {
    const Eigen::VectorXd q = random_q(m, rng, 0.2);
    Eigen::VectorXd seed = q;
    seed[0] += 0.02;
    const IkResult a = solve_ik(m, m.fk(q), seed, plain, scratch);
    const IkResult b = solve_ik(m, m.fk(q), seed, pulled, scratch);
    if (!a.accepted || !b.accepted) continue;
    ++both;
    const auto [em, er] = pose_residual(m, b.q, m.fk(q));
    ASSERT_LE(em, pulled.execution_tolerance_m);
    ASSERT_LE(er, pulled.execution_tolerance_rad);
    plain_dist += (a.q - mid).norm();
    pulled_dist += (b.q - mid).norm();
  }
  EXPECT_GE(both, 290);
  EXPECT_LT(pulled_dist, 0.99 * plain_dist);  // the pull does move towards mid-range
}

// A joint resting on its bound no longer stalls a redundant arm: with the joint taken out of the
// step, the others solve targets that the clamped solver leaves unsolved. Seeds put one random
// joint on a bound, and the target lies where the unconstrained step would push it further out.
TEST(Ik, RedundantArmReleasesJointsRestingOnABound) {
  const ArmModel m = load("kino");
  IkScratch scratch;
  IkOptions released, clamped;
  clamped.release_bound_joints = false;
  std::mt19937 rng(12);
  int with = 0, without = 0;
  const int trials = 400;
  for (int t = 0; t < trials; ++t) {
    Eigen::VectorXd q = random_q(m, rng, 0.3);
    const int j = std::uniform_int_distribution<int>(0, 6)(rng);
    const bool upper = std::uniform_int_distribution<int>(0, 1)(rng) == 1;
    Eigen::VectorXd seed = q;
    seed[j] = upper ? m.limits().upper[j] : m.limits().lower[j];
    // The target: the seed's pose moved as joint j would move past its bound, by 0.1 rad.
    Eigen::VectorXd past = seed;
    past[j] += upper ? 0.1 : -0.1;
    const geometry::Pose target = m.fk(past);
    with += solve_ik(m, target, seed, released, scratch).accepted;
    without += solve_ik(m, target, seed, clamped, scratch).accepted;
  }
  EXPECT_GT(with, without + trials / 20) << with << " vs " << without;
}

TEST(Ik, FailureNamesAreWireCodes) {
  EXPECT_EQ(to_string(IkFailure::ik_residual), "ik_residual");
  EXPECT_EQ(to_string(IkFailure::ik_joint_limit), "ik_joint_limit");
  EXPECT_EQ(to_string(IkFailure::ik_seed_out_of_limits), "ik_seed_out_of_limits");
}

}  // namespace
}  // namespace gptpolicy::kinematics
