#include "gptpolicy/geometry/so3.hpp"

#include <gtest/gtest.h>

#include <random>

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
  // The branch: below the threshold slerp takes nlerp, above it the exponential map.
  ASSERT_TRUE(slerp_uses_nlerp(a, b));
  EXPECT_TRUE(
      slerp_uses_nlerp(a, Eigen::Quaterniond(Eigen::AngleAxisd(0.9e-6, Eigen::Vector3d::UnitX()))));
  EXPECT_FALSE(
      slerp_uses_nlerp(a, Eigen::Quaterniond(Eigen::AngleAxisd(1.1e-6, Eigen::Vector3d::UnitX()))));
  EXPECT_FALSE(
      slerp_uses_nlerp(a, Eigen::Quaterniond(Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))));
  // Its result is nlerp's, bit for bit, and that is the half-way rotation computed by hand:
  // (0, sin(theta/4), 0, cos(theta/4)) to double precision at theta = 1e-8.
  const Eigen::Quaterniond m = slerp(a, b, 0.5);
  const Eigen::Quaterniond n = nlerp(a, b, 0.5);
  EXPECT_EQ(m.coeffs(), n.coeffs());
  EXPECT_NEAR(m.norm(), 1.0, 1e-15);
  EXPECT_NEAR(m.y(), 0.25e-8, 1e-20);
  EXPECT_EQ(m.x(), 0.0);
  EXPECT_EQ(m.z(), 0.0);
  EXPECT_NEAR(m.w(), 1.0, 1e-16);
  // b on the other hemisphere: nlerp flips it and still lands half-way, w > 0 like a.
  const Eigen::Quaterniond flipped(-b.w(), -b.x(), -b.y(), -b.z());
  ASSERT_TRUE(slerp_uses_nlerp(a, flipped));
  const Eigen::Quaterniond f = slerp(a, flipped, 0.5);
  EXPECT_GT(f.w(), 0.0);
  EXPECT_NEAR(f.y(), 0.25e-8, 1e-20);
  // Ends: s = 0 gives a, s = 1 gives b (up to sign) on the nlerp branch too.
  EXPECT_TRUE(slerp(a, b, 0.0).coeffs().isApprox(a.coeffs(), 1e-15));
  EXPECT_TRUE(slerp(a, b, 1.0).coeffs().isApprox(b.coeffs(), 1e-15));
}

TEST(So3, HalfTurnInterpolatesThroughAValidRotation) {
  const Eigen::Quaterniond a = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond b(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()));
  EXPECT_NEAR(angle_between(a, slerp(a, b, 0.5)), M_PI / 2, 1e-9);
}

}  // namespace
}  // namespace gptpolicy::geometry
