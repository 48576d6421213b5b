#include "gptpolicy/kinematics/arm_model.hpp"

#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <random>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/geometry/so3.hpp"
#include "gptpolicy/kinematics/kdl_chain.hpp"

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

Eigen::VectorXd random_q(const ArmModel& m, std::mt19937& rng) {
  Eigen::VectorXd q(m.dof());
  for (int i = 0; i < m.dof(); ++i)
    q[i] = std::uniform_real_distribution<double>(m.limits().lower[i], m.limits().upper[i])(rng);
  return q;
}

class ArmModelTest : public ::testing::TestWithParam<std::string> {};

TEST_P(ArmModelTest, LoadsItsJointsWithTheirLimits) {
  const ArmModel m = load(GetParam());
  const bool kino = GetParam() == std::string("kino");
  ASSERT_EQ(m.dof(), kino ? 7 : 6);
  EXPECT_EQ(m.joint_names().front(), kino ? "Ljoint1" : "joint1");
  for (int i = 0; i < m.dof(); ++i) EXPECT_LT(m.limits().lower[i], m.limits().upper[i]);
  EXPECT_GT(m.reach(), 0.5);
  EXPECT_LT(m.reach(), 1.0);
}

TEST_P(ArmModelTest, FkAndJacobianMatchKdl) {
  const ArmModel m = load(GetParam());
  KDL::ChainFkSolverPos_recursive fk(kdl_chain(m));
  KDL::ChainJntToJacSolver jac(kdl_chain(m));
  std::mt19937 rng(21);
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    KDL::JntArray kq(m.dof());
    kq.data = q;
    KDL::Frame f;
    ASSERT_GE(fk.JntToCart(kq, f), 0);
    KDL::Jacobian kj(m.dof());
    ASSERT_GE(jac.JntToJac(kq, kj), 0);
    geometry::Pose tip;
    Jacobian j;
    m.fk_jacobian(q, tip, j);
    const geometry::Pose p = m.fk(q);
    for (int r = 0; r < 3; ++r) ASSERT_NEAR(p.position[r], f.p(r), 1e-12);
    double x, y, z, w;
    f.M.GetQuaternion(x, y, z, w);
    ASSERT_LT(geometry::angle_between(p.orientation, Eigen::Quaterniond(w, x, y, z)), 1e-9);
    ASSERT_TRUE(tip.position.isApprox(p.position, 1e-12));
    ASSERT_TRUE(j.isApprox(kj.data, 1e-9)) << j << "\n" << kj.data;
  }
}

TEST_P(ArmModelTest, JacobianMatchesFiniteDifferences) {
  const ArmModel m = load(GetParam());
  std::mt19937 rng(22);
  const double h = 1e-7;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = random_q(m, rng);
    geometry::Pose tip;
    Jacobian j;
    m.fk_jacobian(q, tip, j);
    for (int k = 0; k < 6; ++k) {
      Eigen::VectorXd qh = q;
      qh[k] += h;
      const geometry::Pose ph = m.fk(qh);
      const Eigen::Vector3d v = (ph.position - tip.position) / h;
      const Eigen::Vector3d w = geometry::log_map(ph.orientation * tip.orientation.conjugate()) / h;
      ASSERT_LT((v - j.col(k).head<3>()).norm(), 1e-5);
      ASSERT_LT((w - j.col(k).tail<3>()).norm(), 1e-5);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, ArmModelTest, ::testing::Values("yam", "arx_x5", "kino"));

// Both of Kino's arms are the same chain from their own base (one model serves both slots).
TEST(ArmModel, KinoArmsAreTheSameChain) {
  const auto urdf = asset_dir() / "robots" / "kino" / "kino.urdf";
  const auto left = ArmModel::from_urdf_file(urdf, "Larm00_link", "Larm08_link");
  const auto right = ArmModel::from_urdf_file(urdf, "Rarm00_link", "Rarm08_link");
  ASSERT_EQ(right.dof(), 7);
  EXPECT_EQ(left.limits().lower, right.limits().lower);
  EXPECT_EQ(left.limits().upper, right.limits().upper);
  std::mt19937 rng(3);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = random_q(left, rng);
    const auto a = left.fk(q), b = right.fk(q);
    ASSERT_LT((a.position - b.position).norm(), 1e-12);
    ASSERT_LT(geometry::angle_between(a.orientation, b.orientation), 1e-12);
  }
}

TEST(ArmModel, YamTcpIsTheCalibratedGraspSite) {
  // grasp_site: 0.1347 m along link_6 z, so the TCP sits 0.1347 m beyond the flange.
  const std::string urdf = asset_dir() / "robots/yam/yam.urdf";
  const ArmModel tcp = ArmModel::from_urdf_file(urdf, "base", "tcp");
  const ArmModel flange = ArmModel::from_urdf_file(urdf, "base", "flange");
  std::mt19937 rng(3);
  const Eigen::VectorXd q = random_q(tcp, rng);
  const geometry::Pose a = tcp.fk(q), b = flange.fk(q);
  EXPECT_NEAR((a.position - b.position).norm(), 0.1347, 1e-12);
  EXPECT_TRUE((b.inverse() * a).position.isApprox(Eigen::Vector3d(0, 0, 0.1347), 1e-12));
}

TEST(ArmModel, ArxTcpIsAlongLink6XWithToolZThere) {
  const std::string urdf = asset_dir() / "robots/arx_x5/arx_x5.urdf";
  const ArmModel tcp = ArmModel::from_urdf_file(urdf, "base_link", "tcp");
  const ArmModel flange = ArmModel::from_urdf_file(urdf, "base_link", "flange");
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(6);
  const geometry::Pose rel = flange.fk(q).inverse() * tcp.fk(q);
  EXPECT_TRUE(rel.position.isApprox(Eigen::Vector3d(0.145, 0, 0), 1e-12));
  EXPECT_TRUE(
      (rel.orientation * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX(), 1e-9));
  EXPECT_TRUE(
      (rel.orientation * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitY(), 1e-9));
}

TEST(ArmModel, BrokenModelsAreClearErrors) {
  EXPECT_THROW(ArmModel::from_urdf_string("<robot>", "base", "tcp"), std::runtime_error);
  try {
    ArmModel::from_urdf_file(asset_dir() / "robots/yam/yam.urdf", "base", "hand");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("hand"), std::string::npos);
  }
  EXPECT_THROW(ArmModel::from_urdf_file("/nonexistent.urdf", "a", "b"), std::runtime_error);
}

}  // namespace
}  // namespace gptpolicy::kinematics
