#include "gptpolicy/geometry/pose.hpp"

#include <limits>
#include <random>

#include <gtest/gtest.h>

namespace gptpolicy::geometry {
namespace {

TEST(Pose, XyzquatWireOrderIsXyzThenXyzw) {
  const std::array<double, 7> v = {0.1, -0.2, 0.3, 0.0, 0.0, 1.0, 0.0};
  auto p = pose_from_xyzquat(v);
  ASSERT_TRUE(p);
  EXPECT_EQ(p->position, Eigen::Vector3d(0.1, -0.2, 0.3));
  EXPECT_DOUBLE_EQ(p->orientation.z(), 1.0);
  EXPECT_DOUBLE_EQ(p->orientation.w(), 0.0);
  EXPECT_EQ(to_xyzquat(*p), v);
}

TEST(Pose, NonUnitQuaternionIsNormalized) {
  const std::array<double, 7> v = {0, 0, 0, 0.0, 0.0, 0.0, 2.0};
  auto p = pose_from_xyzquat(v);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->orientation.w(), 1.0);
  const std::array<double, 7> r = {0, 0, 0, 1.0, 1.0, 1.0, 1.0};
  EXPECT_NEAR(pose_from_xyzquat(r)->orientation.norm(), 1.0, 1e-15);
}

TEST(Pose, NormalizationIsIdempotent) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 10000; ++i) {
    const std::array<double, 7> v = {0, 0, 0, u(rng), u(rng), u(rng), u(rng)};
    const auto once = to_xyzquat(*pose_from_xyzquat(v));
    ASSERT_EQ(to_xyzquat(*pose_from_xyzquat(once)), once) << i;
  }
}

TEST(Pose, ZeroNanInfinityAndWrongLengthAreErrors) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const std::array<double, 7> zero = {0, 0, 0, 0, 0, 0, 0};
  EXPECT_EQ(pose_from_xyzquat(zero).error().code, PoseErrorCode::zero_quaternion);
  const std::array<double, 7> tiny = {0, 0, 0, 1e-12, 0, 0, 0};
  EXPECT_EQ(pose_from_xyzquat(tiny).error().code, PoseErrorCode::zero_quaternion);
  const std::array<double, 7> with_nan = {0, nan, 0, 0, 0, 0, 1};
  EXPECT_EQ(pose_from_xyzquat(with_nan).error().code, PoseErrorCode::non_finite);
  const std::array<double, 7> with_inf = {0, 0, 0, 0, 0, inf, 1};
  EXPECT_EQ(pose_from_xyzquat(with_inf).error().code, PoseErrorCode::non_finite);
  const std::array<double, 6> six = {0, 0, 0, 0, 0, 1};
  EXPECT_EQ(pose_from_xyzquat(six).error().code, PoseErrorCode::wrong_length);
  const std::array<double, 7> seven = {0, 0, 0, 0, 0, 0, 1};
  EXPECT_EQ(pose_from_xyzrpy(seven).error().code, PoseErrorCode::wrong_length);
  const std::array<double, 6> rpy_nan = {0, 0, 0, nan, 0, 0};
  EXPECT_EQ(pose_from_xyzrpy(rpy_nan).error().code, PoseErrorCode::non_finite);
}

TEST(Pose, XyzrpyRoundTripsThroughXyzquat) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1), ang(-M_PI, M_PI), pit(-1.5, 1.5);
  for (int i = 0; i < 10000; ++i) {
    const std::array<double, 6> v = {u(rng), u(rng), u(rng), ang(rng), pit(rng), ang(rng)};
    auto p = pose_from_xyzrpy(v);
    ASSERT_TRUE(p);
    auto q = pose_from_xyzquat(to_xyzquat(*p));
    ASSERT_TRUE(q);
    ASSERT_LT(rotation_distance(*p, *q), 1e-12);
    const auto back = to_xyzrpy(*q);
    auto r = pose_from_xyzrpy(back);
    ASSERT_LT(rotation_distance(*p, *r), 1e-9);
    ASSERT_LT(translation_distance(*p, *r), 1e-15);
  }
}

TEST(Pose, CompositionAndInverse) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    const std::array<double, 7> va = {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
    const std::array<double, 7> vb = {u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
    const Pose a = *pose_from_xyzquat(va), b = *pose_from_xyzquat(vb);
    const Pose id = a * a.inverse();
    ASSERT_LT(id.position.norm(), 1e-12);
    ASSERT_LT(rotation_distance(id, Pose::identity()), 1e-7);
    const Eigen::Vector3d x(u(rng), u(rng), u(rng));
    ASSERT_TRUE((a * b).transform(x).isApprox(a.transform(b.transform(x)), 1e-12));
    ASSERT_TRUE((a.isometry() * x).isApprox(a.transform(x), 1e-12));
  }
}

TEST(Pose, InterpolationIsLinearInPositionAndSlerpInRotation) {
  const Pose a = *pose_from_xyzrpy(std::array<double, 6>{0, 0, 0, 0, 0, 0});
  const Pose b = *pose_from_xyzrpy(std::array<double, 6>{0.08, 0, 0.04, 0, 0, 0.7});
  const Pose m = interpolate(a, b, 0.25);
  EXPECT_TRUE(m.position.isApprox(Eigen::Vector3d(0.02, 0, 0.01)));
  EXPECT_NEAR(rotation_distance(a, m), 0.175, 1e-12);
  EXPECT_LT(rotation_distance(interpolate(a, b, 1.0), b), 1e-12);
  EXPECT_LT(translation_distance(interpolate(a, b, 0.0), a), 1e-15);
}

}  // namespace
}  // namespace gptpolicy::geometry
