// Midpoint triangulation: exact rays meet at the point, near-parallel and behind-the-camera
// geometry is refused, and noise moves the point by about the noise.
#include "gptpolicy/perception/triangulation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

namespace gptpolicy::perception {
namespace {

// The ray from origin through target (direction deliberately not unit length).
Ray through(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double scale = 3.0) {
  return {origin, scale * (target - origin)};
}

TEST(Triangulation, TwoExactRaysMeetAtThePoint) {
  const Eigen::Vector3d p(0.3, -0.1, 0.05);
  const Ray a = through({0.0, 0.2, 0.5}, p), b = through({0.4, 0.3, 0.45}, p, 0.5);
  const auto t = triangulate_midpoint(a, b);
  ASSERT_TRUE(t.valid()) << to_string(t.status);
  ASSERT_TRUE(t.midpoint);
  EXPECT_LT((*t.midpoint - p).norm(), 1e-9);
  EXPECT_LT(t.gap_m, 1e-9);
  // Depths are distances along the unit rays to the point; the parallax is the angle between.
  EXPECT_NEAR(t.depth_a, (p - a.origin).norm(), 1e-9);
  EXPECT_NEAR(t.depth_b, (p - b.origin).norm(), 1e-9);
  const double angle = std::acos(a.direction.normalized().dot(b.direction.normalized()));
  EXPECT_NEAR(t.parallax_rad, angle, 1e-12);
}

TEST(Triangulation, SkewRaysGiveTheMidpointOfTheirCommonPerpendicular) {
  // x axis at z = 0 and a line along y at x = 0.5, z = 0.004: closest points (0.5, 0, 0), (0.5, 0,
  // 0.004).
  const Ray a{{-1.0, 0.0, 0.0}, {1.0, 0.0, 0.0}}, b{{0.5, -1.0, 0.004}, {0.0, 1.0, 0.0}};
  const auto t = triangulate_midpoint(a, b);
  ASSERT_TRUE(t.midpoint);
  EXPECT_LT((*t.midpoint - Eigen::Vector3d(0.5, 0.0, 0.002)).norm(), 1e-12);
  EXPECT_NEAR(t.gap_m, 0.004, 1e-12);
  EXPECT_TRUE(t.valid());
  // The same geometry 2 cm apart sees two different points.
  const auto far = triangulate_midpoint(a, {{0.5, -1.0, 0.02}, {0.0, 1.0, 0.0}});
  EXPECT_EQ(far.status, TriangulationStatus::rays_apart);
}

TEST(Triangulation, ParallelAndNearParallelRaysAreRefused) {
  const Ray a{{0, 0, 0}, {0, 0, 1}};
  EXPECT_EQ(triangulate_midpoint(a, {{0.1, 0, 0}, {0, 0, 2}}).status,
            TriangulationStatus::parallel);
  EXPECT_FALSE(triangulate_midpoint(a, {{0.1, 0, 0}, {0, 0, 2}}).midpoint);
  // 0.03 rad apart: the rays meet, but the depth is too uncertain to use.
  const Eigen::Vector3d p(0, 0, 1.0);
  const Ray b = through({std::tan(0.03), 0, 0}, p);
  const auto t = triangulate_midpoint(a, b);
  EXPECT_EQ(t.status, TriangulationStatus::low_parallax);
  ASSERT_TRUE(t.midpoint);
  EXPECT_LT((*t.midpoint - p).norm(), 1e-9);
  // With a looser limit the same rays are a point.
  EXPECT_TRUE(triangulate_midpoint(a, b, {.min_parallax_rad = 0.01}).valid());
}

TEST(Triangulation, APointBehindACameraIsRefused) {
  // The rays cross at (0, 0, 1), but camera b looks away from it.
  const Eigen::Vector3d p(0, 0, 1);
  const Ray a = through({0, 0, 0}, p);
  const Ray b{{1, 0, 1}, {1, 0, 0}};
  const auto t = triangulate_midpoint(a, b);
  EXPECT_EQ(t.status, TriangulationStatus::behind_camera);
  EXPECT_LT(t.depth_b, 0.0);
  const auto both = triangulate_midpoint({{0, 0, 0}, {0, 0, -1}}, {{1, 0, 1}, {1, 0, 0}});
  EXPECT_EQ(both.status, TriangulationStatus::behind_camera);
}

TEST(Triangulation, ZeroOrNonFiniteDirectionsAreNoPoint) {
  EXPECT_FALSE(triangulate_midpoint({{0, 0, 0}, {0, 0, 0}}, {{1, 0, 0}, {0, 0, 1}}).midpoint);
  EXPECT_FALSE(triangulate_midpoint({{0, 0, 0}, {NAN, 0, 1}}, {{1, 0, 0}, {0, 0, 1}}).valid());
}

TEST(Triangulation, NoiseMovesThePointByAboutTheNoise) {
  // Two wrist-like views 0.2 m apart, 0.4 m from the point; ray directions perturbed by 1 mrad.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1e-3);
  const Eigen::Vector3d p(0.35, 0.0, 0.02), oa(0.2, 0.1, 0.35), ob(0.2, -0.1, 0.35);
  double worst = 0.0;
  int valid = 0;
  for (int i = 0; i < 200; ++i) {
    Eigen::Vector3d da = (p - oa).normalized(), db = (p - ob).normalized();
    da += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    db += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    const auto t = triangulate_midpoint({oa, da}, {ob, db});
    ASSERT_TRUE(t.midpoint);
    valid += t.valid();
    worst = std::max(worst, (*t.midpoint - p).norm());
  }
  // 1 mrad at 0.4 m is 0.4 mm per ray; with ~0.5 rad parallax the error stays within a few mm.
  EXPECT_LT(worst, 0.005);
  EXPECT_EQ(valid, 200);
}

}  // namespace
}  // namespace gptpolicy::perception
