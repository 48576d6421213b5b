#include "gptpolicy/geometry/rpy.hpp"

#include <random>

#include <gtest/gtest.h>

namespace gptpolicy::geometry {
namespace {

TEST(Rpy, PaperExampleQuaternionPointsToolZDownAndKeepsToolX) {
  // Paper P1: xyzw = [1, 0, 0, 0] points tool +z along base -z and tool +x along base +x.
  const Eigen::Quaterniond q(0.0, 1.0, 0.0, 0.0);  // Eigen takes w first
  const Eigen::Matrix3d r = q.toRotationMatrix();
  EXPECT_TRUE(r.col(2).isApprox(Eigen::Vector3d(0, 0, -1)));
  EXPECT_TRUE(r.col(0).isApprox(Eigen::Vector3d(1, 0, 0)));
  const Eigen::Vector3d rpy = rpy_from_quaternion(q);
  EXPECT_NEAR(std::abs(rpy.x()), M_PI, 1e-12);
  EXPECT_NEAR(rpy.y(), 0.0, 1e-12);
  EXPECT_NEAR(rpy.z(), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(quaternion_from_rpy(M_PI, 0, 0).x()), 1.0, 1e-12);
}

TEST(Rpy, ConventionIsFixedAxisXyzSoYawIsAppliedLast) {
  const double roll = 0.3, pitch = -0.4, yaw = 1.1;
  const Eigen::Matrix3d expected = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                    Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                    Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                       .toRotationMatrix();
  EXPECT_TRUE(quaternion_from_rpy(roll, pitch, yaw).toRotationMatrix().isApprox(expected, 1e-12));
  // A pure yaw turns base +x towards base +y.
  const Eigen::Vector3d x = quaternion_from_rpy(0, 0, M_PI / 2) * Eigen::Vector3d::UnitX();
  EXPECT_TRUE(x.isApprox(Eigen::Vector3d::UnitY(), 1e-12));
}

TEST(Rpy, RoundTripOnRandomAnglesAwayFromGimbalLock) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ang(-M_PI, M_PI), pit(-1.5, 1.5);
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d in(ang(rng), pit(rng), ang(rng));
    const Eigen::Vector3d out = rpy_from_quaternion(quaternion_from_rpy(in.x(), in.y(), in.z()));
    const Eigen::Quaterniond a = quaternion_from_rpy(in.x(), in.y(), in.z());
    const Eigen::Quaterniond b = quaternion_from_rpy(out.x(), out.y(), out.z());
    ASSERT_NEAR(std::abs(a.dot(b)), 1.0, 1e-12) << i;
    ASSERT_NEAR(out.y(), in.y(), 1e-9) << i;
  }
}

TEST(Rpy, GimbalLockStillReproducesTheRotation) {
  for (double pitch : {M_PI / 2, -M_PI / 2}) {
    const Eigen::Quaterniond q = quaternion_from_rpy(0.4, pitch, -0.9);
    const Eigen::Vector3d rpy = rpy_from_quaternion(q);
    EXPECT_DOUBLE_EQ(rpy.z(), 0.0);
    const Eigen::Quaterniond back = quaternion_from_rpy(rpy.x(), rpy.y(), rpy.z());
    EXPECT_NEAR(std::abs(q.dot(back)), 1.0, 1e-9);
  }
}

}  // namespace
}  // namespace gptpolicy::geometry
