#include "gptpolicy/motion/path.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/geometry/rpy.hpp"

namespace gptpolicy::motion {
namespace {

geometry::Pose pose(double x, double y, double z, double yaw = 0.0) {
  geometry::Pose p;
  p.position = {x, y, z};
  p.orientation = geometry::quaternion_from_rpy(M_PI, 0, yaw);
  return p;
}

TEST(Path, SampleCountIsTheLargerOfGeometricAndTemporal) {
  const SamplingLimits l;  // 0.005 m, 0.035 rad, 0.08 m/s, 0.5 rad/s, 100 Hz
  EXPECT_EQ(segment_sample_count(pose(0.3, 0, 0.2), pose(0.38, 0, 0.2), l), 100);
  EXPECT_EQ(segment_sample_count(pose(0.3, 0, 0.2), pose(0.3, 0, 0.2, 0.7), l), 140);
  SamplingLimits fast = l;
  fast.linear_speed_mps = 10.0;
  EXPECT_EQ(segment_sample_count(pose(0.3, 0, 0.2), pose(0.38, 0, 0.2), fast), 16);
  EXPECT_EQ(segment_sample_count(pose(0.3, 0, 0.2), pose(0.3, 0, 0.2), l), 0);
  EXPECT_NEAR(segment_min_duration(pose(0.3, 0, 0.2), pose(0.38, 0, 0.2), l), 1.0, 1e-12);
}

TEST(Path, SamplesFollowEq2AndEndExactlyOnTheTarget) {
  const geometry::Pose a = pose(0.3, 0, 0.2), b = pose(0.36, 0.04, 0.1, 0.5);
  const auto s = sample_segment(a, b, 10);
  ASSERT_EQ(s.size(), 10u);
  EXPECT_EQ(s.back().position, b.position);
  for (int k = 1; k <= 10; ++k) {
    const double u = k / 10.0;
    EXPECT_TRUE(s[k - 1].position.isApprox((1 - u) * a.position + u * b.position, 1e-12));
    EXPECT_NEAR(geometry::rotation_distance(a, s[k - 1]), u * geometry::rotation_distance(a, b),
                1e-9);
  }
}

}  // namespace
}  // namespace gptpolicy::motion
