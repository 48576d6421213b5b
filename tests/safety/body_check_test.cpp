// The mobile body in the safety layer (issue 14): the base footprint in the floor plane against
// the scene (exact distances of rectangles by hand), and the robot's own torso and head, carried
// with the arms' mounts, against the scene.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/safety/base_check.hpp"
#include "gptpolicy/safety/collision_model.hpp"

namespace gptpolicy::safety {
namespace {

Obstacle box(const std::string& name, Eigen::Vector3d centre, Eigen::Vector3d half,
             double yaw = 0.0) {
  Obstacle o;
  o.name = name;
  o.shape = Obstacle::Shape::box;
  o.pose.position = centre;
  o.pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  o.half_extents = half;
  return o;
}

TEST(BaseCheck, FootprintDistancesAreTheRectanglesGaps) {
  const BaseFootprint base{{0.26, 0.23}, 1.3};
  const Obstacle table = box("table", {1.3, 0.0, 0.73}, {0.3, 0.5, 0.02});
  // Base at x 0.5: its front at 0.76, the table's edge at 1.0.
  EXPECT_NEAR(*base_obstacle_distance(base, {0.5, 0.0, 0.0}, table), 0.24, 1e-12);
  // Turned by 90 degrees the front is the 0.23 half width: 0.27 m.
  EXPECT_NEAR(*base_obstacle_distance(base, {0.5, 0.0, M_PI / 2}, table), 0.27, 1e-9);
  // Corner to corner: the base at (0.6, 0.8), the table's corner at (1.0, 0.5).
  EXPECT_NEAR(*base_obstacle_distance(base, {0.6, 0.8, 0.0}, table),
              std::hypot(1.0 - 0.86, 0.8 - 0.23 - 0.5), 1e-9);
  EXPECT_DOUBLE_EQ(*base_obstacle_distance(base, {0.9, 0.0, 0.0}, table), 0.0);  // overlapping
  // An obstacle wholly above the footprint's height, or below the floor, is not in its way.
  const Obstacle lamp = box("lamp", {0.5, 0.0, 2.0}, {0.1, 0.1, 0.1});
  EXPECT_FALSE(base_obstacle_distance(base, {0.5, 0.0, 0.0}, lamp));
  // A path: the first sample under the margin is reported.
  const std::vector<Eigen::Vector3d> path = {{0.5, 0, 0}, {0.6, 0, 0}, {0.735, 0, 0}, {0.9, 0, 0}};
  const auto hit = check_base_path(base, path, {table}, 0.01);
  ASSERT_TRUE(hit);
  EXPECT_EQ(hit->sample, 2);
  EXPECT_EQ(hit->obstacle, "table");
  EXPECT_NEAR(hit->distance_m, 0.005, 1e-9);
  EXPECT_FALSE(check_base_path(base, {{0.5, 0, 0}, {0.6, 0, 0}}, {table}, 0.01));
  // The robot's own body (an attached obstacle) moves with it and is never in its way.
  Obstacle torso = box("torso", {0.5, 0.0, 0.8}, {0.1, 0.15, 0.3});
  torso.attached = geometry::Pose{};
  EXPECT_FALSE(check_base_path(base, {{0.5, 0, 0}}, {torso}, 0.01));
}

// Kino's head sphere (radius 0.14, 1.0 m above the waist) against the room's left wall (its face
// at y = 2.95): the separation the model reports is the one computed by hand from the mounts.
TEST(BodyCheck, TheTorsoAndHeadFollowTheMountsAgainstTheScene) {
  const auto p = robot::load_robot_profile("kino");
  std::vector<std::string> names;
  for (const auto& a : p.arms) names.push_back(a.name);
  std::vector<geometry::Pose> mounts;
  for (size_t a = 0; a < p.arms.size(); ++a) mounts.push_back(p.body->mount(a, p.body->home()));
  auto model = CollisionModel::build(p.model, p.urdf, names, mounts, p.safety);
  const auto at = [&](double y) {
    Eigen::VectorXd b = p.body->home();
    b[1] = y;
    b[2] = M_PI / 2;  // facing the left wall
    std::vector<geometry::Pose> m;
    for (size_t a = 0; a < p.arms.size(); ++a) m.push_back(p.body->mount(a, b));
    model.set_mounts(m);
    return model.body_scene_separation();
  };
  // The head's centre is on the base's axis at the waist's lean 0: the torso box (half depth
  // 0.1) is nearer the wall than the head sphere (0.14) only by their sizes.
  const auto far = at(2.0);
  ASSERT_TRUE(far.valid);
  EXPECT_NEAR(far.distance_m, 2.95 - 2.0 - 0.14, 1e-6);  // the head sphere is the nearest
  EXPECT_EQ(far.a.name, "body/head");
  EXPECT_EQ(far.b.name, "scene/wall_left");
  const auto touching = at(2.95 - 0.10);
  EXPECT_LT(touching.distance_m, 0.0);  // both the torso's front and the head are in the wall
}

}  // namespace
}  // namespace gptpolicy::safety
