#include "gptpolicy/perception/camera.hpp"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace gptpolicy::perception {
namespace {

// A 640 x 480 camera at (0.3, 0.1, 0.9) looking straight down (OpenCV z = world -z), image x
// along world +y: written out by hand, not computed by the code under test.
CameraModel looking_down() {
  CameraModel c;
  c.name = "top";
  c.width = 640;
  c.height = 480;
  c.fx = 400.0;
  c.fy = 410.0;
  c.cx = 320.5;
  c.cy = 239.5;
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, 1, 0);   // camera x in the world
  r.col(1) = Eigen::Vector3d(1, 0, 0);   // camera y
  r.col(2) = Eigen::Vector3d(0, 0, -1);  // camera z (forward)
  c.world_from_camera.orientation = Eigen::Quaterniond(r);
  c.world_from_camera.position = Eigen::Vector3d(0.3, 0.1, 0.9);
  return c;
}

TEST(Camera, ProjectsAWorldPointByThePinholeFormula) {
  const CameraModel c = looking_down();
  // 0.9 m below the camera, 0.09 m along world +y (camera x), 0.045 m along world +x (camera y).
  const auto px = c.project({0.345, 0.19, 0.0});
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 400.0 * 0.09 / 0.9 + 320.5, 1e-9);
  EXPECT_NEAR(px->y(), 410.0 * 0.045 / 0.9 + 239.5, 1e-9);
  // The point straight below the camera is the principal point.
  const auto centre = c.project({0.3, 0.1, 0.2});
  ASSERT_TRUE(centre);
  EXPECT_NEAR(centre->x(), 320.5, 1e-9);
  EXPECT_NEAR(centre->y(), 239.5, 1e-9);
}

TEST(Camera, PointsBehindOrInTheCameraPlaneHaveNoPixel) {
  const CameraModel c = looking_down();
  EXPECT_FALSE(c.project({0.3, 0.1, 1.5}));   // above the camera, behind it
  EXPECT_FALSE(c.project({0.5, 0.4, 0.9}));   // in the camera's plane
  EXPECT_FALSE(c.project({0.3, 0.1, 0.9}));   // the centre of projection itself
  EXPECT_TRUE(c.project({0.3, 0.1, 0.899}));  // just in front
}

TEST(Camera, RayThroughThePrincipalPointIsTheViewingDirection) {
  const CameraModel c = looking_down();
  const Eigen::Vector3d r = c.ray({320.5, 239.5});
  EXPECT_NEAR((r - Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-12);
  // A pixel fx to the right of the centre is 45 degrees off the axis, towards camera x (world +y).
  const Eigen::Vector3d r45 = c.ray({720.5, 239.5});
  EXPECT_NEAR(r45.norm(), 1.0, 1e-12);
  EXPECT_NEAR((r45 - Eigen::Vector3d(0, 1, -1).normalized()).norm(), 0.0, 1e-12);
}

TEST(Camera, ProjectionAndRayAreInverseForRandomPixelsDepthsAndPoses) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    CameraModel c = looking_down();
    c.world_from_camera.orientation =
        Eigen::Quaterniond(Eigen::Vector4d(u(rng), u(rng), u(rng), u(rng)).normalized());
    c.world_from_camera.position = Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Vector2d pixel(320 + 320 * u(rng), 240 + 240 * u(rng));
    const double depth = 0.2 + 2.0 * (u(rng) + 1.0);
    const Eigen::Vector3d point = c.world_from_camera.position + depth * c.ray(pixel);
    const auto back = c.project(point);
    ASSERT_TRUE(back) << trial;
    EXPECT_LT((*back - pixel).norm(), 1e-7) << trial;
    // The opposite point along the ray is behind the camera.
    EXPECT_FALSE(c.project(c.world_from_camera.position - depth * c.ray(pixel))) << trial;
  }
}

TEST(Camera, IntrinsicsFromTheVerticalFieldOfView) {
  const CameraModel c = pinhole_from_fovy(640, 480, 60.0 * M_PI / 180.0);
  EXPECT_EQ(c.width, 640);
  EXPECT_EQ(c.height, 480);
  // tan(30 deg) = 1 / sqrt(3): fy = 240 sqrt(3).
  EXPECT_NEAR(c.fy, 240.0 * std::sqrt(3.0), 1e-9);
  EXPECT_DOUBLE_EQ(c.fx, c.fy);
  EXPECT_DOUBLE_EQ(c.cx, 320.0);
  EXPECT_DOUBLE_EQ(c.cy, 240.0);
  // The top and bottom image edges are fovy / 2 off the axis.
  const Eigen::Vector3d top = c.ray({320.0, 0.0});
  EXPECT_NEAR(std::acos(top.dot(Eigen::Vector3d::UnitZ())), 30.0 * M_PI / 180.0, 1e-12);
  const Eigen::Vector3d bottom = c.ray({320.0, 480.0});
  EXPECT_NEAR(std::acos(bottom.dot(Eigen::Vector3d::UnitZ())), 30.0 * M_PI / 180.0, 1e-12);
}

TEST(Camera, JsonCarriesIntrinsicsPoseAndConvention) {
  const CameraModel c = looking_down();
  const auto j = c.to_json();
  EXPECT_EQ(j["name"], "top");
  EXPECT_EQ(j["width"], 640);
  EXPECT_EQ(j["height"], 480);
  EXPECT_DOUBLE_EQ(j["intrinsics"]["fx"].get<double>(), 400.0);
  EXPECT_DOUBLE_EQ(j["intrinsics"]["fy"].get<double>(), 410.0);
  EXPECT_DOUBLE_EQ(j["intrinsics"]["cx"].get<double>(), 320.5);
  EXPECT_DOUBLE_EQ(j["intrinsics"]["cy"].get<double>(), 239.5);
  const auto& xyzquat = j["world_from_camera_xyzquat"];
  ASSERT_EQ(xyzquat.size(), 7u);
  EXPECT_DOUBLE_EQ(xyzquat[0].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(xyzquat[2].get<double>(), 0.9);
  EXPECT_NE(j["convention"].get<std::string>().find("opencv"), std::string::npos);
}

}  // namespace
}  // namespace gptpolicy::perception
