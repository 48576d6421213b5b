#include "gptpolicy/geometry/so3.hpp"

#include <random>

#include <gtest/gtest.h>

namespace gptpolicy::geometry {
namespace {

Eigen::Quaterniond random_quaternion(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  return q.normalized();
}

bool same_rotation(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double tol) {
  return std::abs(std::abs(a.dot(b)) - 1.0) < tol;
}

TEST(So3, ExpOfLogIsIdentityOnRandomRotations) {
  std::mt19937 rng(1);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Quaterniond q = random_quaternion(rng);
    const Eigen::Vector3d w = log_map(q);
    ASSERT_LE(w.norm(), M_PI + 1e-12);
    ASSERT_TRUE(same_rotation(exp_map(w), q, 1e-12)) << i;
  }
}

TEST(So3, LogOfExpRecoversVectorsInsideThePiBall) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 20000; ++i) {
    Eigen::Vector3d w(u(rng), u(rng), u(rng));
    w *= (M_PI - 1e-6) * std::abs(u(rng)) / std::max(w.norm(), 1e-9);
    ASSERT_TRUE(log_map(exp_map(w)).isApprox(w, 1e-9) || w.norm() < 1e-12) << i;
  }
}

TEST(So3, LogIsAccurateForTinyAngles) {
  const Eigen::Vector3d w(1e-10, -2e-10, 3e-11);
  EXPECT_TRUE(log_map(exp_map(w)).isApprox(w, 1e-6));
  EXPECT_EQ(log_map(Eigen::Quaterniond::Identity()).norm(), 0.0);
}

TEST(So3, AngleBetweenIsTheRelativeRotationAngle) {
  const Eigen::Quaterniond a(Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond b(Eigen::AngleAxisd(0.9, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(angle_between(a, b), 0.7, 1e-12);
  // q and -q are the same rotation.
  EXPECT_NEAR(angle_between(a, Eigen::Quaterniond(-b.coeffs())), 0.7, 1e-12);
}

TEST(So3, SlerpHitsEndpointsExactly) {
  std::mt19937 rng(3);
  for (int i = 0; i < 5000; ++i) {
    const auto a = random_quaternion(rng), b = random_quaternion(rng);
    ASSERT_TRUE(same_rotation(slerp(a, b, 0.0), a, 1e-12));
    ASSERT_TRUE(same_rotation(slerp(a, b, 1.0), b, 1e-12));
  }
}

TEST(So3, SlerpHasConstantAngularRateAlongTheShorterArc) {
  std::mt19937 rng(4);
  for (int i = 0; i < 2000; ++i) {
    const auto a = random_quaternion(rng), b = random_quaternion(rng);
    const double total = angle_between(a, b);
    ASSERT_LE(total, M_PI + 1e-12);
    for (double s : {0.1, 0.25, 0.5, 0.8}) {
      ASSERT_NEAR(angle_between(a, slerp(a, b, s)), s * total, 1e-9);
      ASSERT_NEAR(angle_between(slerp(a, b, s), b), (1 - s) * total, 1e-9);
    }
  }
}

TEST(So3, AntipodalQuaternionsGiveNoMotion) {
  // -q is the same rotation: the shorter arc has zero length.
  const Eigen::Quaterniond a(Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()));
  const Eigen::Quaterniond b(-a.coeffs());
  for (double s : {0.0, 0.3, 0.5, 1.0}) EXPECT_TRUE(same_rotation(slerp(a, b, s), a, 1e-12));
}

TEST(So3, SlerpTakesTheShorterArcWhenSignsDisagree) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  Eigen::Quaterniond b(Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitX()));
  b.coeffs() *= -1.0;  // same rotation, opposite hemisphere
  const Eigen::Quaterniond mid = slerp(a, b, 0.5);
  EXPECT_NEAR(angle_between(a, mid), 0.2, 1e-12);
}

TEST(So3, NearlyCoincidentOrientationsUseNlerp) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(Eigen::AngleAxisd(1e-8, Eigen::Vector3d::UnitY()));
  const Eigen::Quaterniond m = slerp(a, b, 0.5);
  EXPECT_NEAR(m.norm(), 1.0, 1e-15);
  EXPECT_NEAR(angle_between(a, m), 0.5e-8, 1e-12);
  EXPECT_TRUE(nlerp(a, b, 0.5).coeffs().isApprox(m.coeffs(), 1e-12));
}

TEST(So3, HalfTurnInterpolatesThroughAValidRotation) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(angle_between(a, slerp(a, b, 0.5)), M_PI / 2, 1e-9);
}

}  // namespace
}  // namespace gptpolicy::geometry
