// The collision model's geometry: what describe() reports, one distance computed by hand, and
// the refusal of URDF mesh geometry.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>

#include "gptpolicy/geometry/rpy.hpp"
#include "gptpolicy/safety/collision_model.hpp"
#include "safety_test_support.hpp"

namespace gptpolicy::safety {
namespace {

using namespace safety::testing;

TEST(Geometry, DescribeListsEveryShapeAtHome) {
  const auto& p = profile("yam");
  const auto m = model_of(p, p.safety);
  CollisionScratch scratch;
  const auto d = m.describe(home2(p), scratch);
  // From yam.urdf: base 3, link_2 9, link_3 6, link_4 3, link_5 3, link_6 9 shapes per arm.
  ASSERT_EQ(d.size(), 2u * 33u + 2u);
  EXPECT_EQ(m.link_names(),
            (std::vector<std::string>{"base", "link_2", "link_3", "link_4", "link_5", "link_6"}));
  // The left base's first sphere: base origin (0 0.25 0) plus its URDF offset (0 0 0.016).
  int spheres_at = 0;
  for (const auto& e : d)
    if (e["body"] == "left/base" && e["shape"] == "sphere" && e["radius_m"] == 0.033) {
      const auto x = e["pose_xyzquat"];
      if (std::abs(double(x[2]) - 0.016) < 1e-12) {
        EXPECT_NEAR(double(x[0]), 0.0, 1e-12);
        EXPECT_NEAR(double(x[1]), 0.25, 1e-12);
        ++spheres_at;
      }
    }
  EXPECT_EQ(spheres_at, 1);
  EXPECT_EQ(d.back()["body"], "scene/top_camera");
  EXPECT_EQ(d[d.size() - 2]["contact_zone"], true);
}

TEST(Geometry, OneSphereSphereDistanceByHand) {
  // A probe sphere 5 cm from the left YAM's finger-end sphere (link_6 (0 0.039 0.087), r 0.01
  // in yam.urdf), along link_6's y axis, away from the rest of the arm. link_6's frame from FK:
  // the TCP is link_6 * (0 0 0.1347, rpy 0 0 -pi/2).
  const auto& p = profile("yam");
  geometry::Pose tcp_link6;
  tcp_link6.position = {0, 0, 0.1347};
  tcp_link6.orientation =
      Eigen::Quaterniond(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitZ()));
  const auto link6 = p.arms[0].base_in_world * p.model.fk(p.home_joints) * tcp_link6.inverse();
  const Eigen::Vector3d centre = link6.transform({0, 0.039, 0.087});
  const Eigen::Vector3d y_axis = link6.orientation * Eigen::Vector3d::UnitY();
  SafetySettings s;
  Obstacle probe;
  probe.name = "probe";
  probe.shape = Obstacle::Shape::sphere;
  probe.radius_m = 0.02;
  probe.pose.position = centre + 0.05 * y_axis;
  s.obstacles.push_back(probe);
  const auto m = model_of(p, s);
  CollisionScratch scratch;
  const auto sep = m.separation(home2(p), 0.05, scratch).arm_scene;
  ASSERT_TRUE(sep.valid);
  EXPECT_TRUE(sep.exact);
  EXPECT_NEAR(sep.distance_m, 0.05 - 0.01 - 0.02, 1e-6);
  EXPECT_EQ(sep.a.name, "left/link_6");
  EXPECT_EQ(sep.b.name, "scene/probe");
  // Beyond the cut-off the same pair is only a lower bound, never above the true distance.
  const auto far = m.separation(home2(p), 0.001, scratch).arm_scene;
  EXPECT_FALSE(far.exact);
  EXPECT_LE(far.distance_m, 0.02 + 1e-9);
}

TEST(Geometry, MeshCollisionGeometryIsRefusedNamingFileAndLink) {
  const auto& p = profile("yam");
  std::ifstream in(p.urdf);
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string from =
      "<geometry><sphere radius=\"0.03\"/></geometry></collision>\n  </link>\n  <joint "
      "name=\"joint6\"";
  const auto at = xml.find("<geometry><sphere radius=\"0.03\"/></geometry>");
  ASSERT_NE(at, std::string::npos);
  // The first sphere of link_4 (the first 0.03 sphere in the file) becomes a mesh.
  xml.replace(at, std::string("<geometry><sphere radius=\"0.03\"/></geometry>").size(),
              "<geometry><mesh filename=\"wrist.stl\"/></geometry>");
  const std::string path = ::testing::TempDir() + "/mesh_yam.urdf";
  std::ofstream(path) << xml;
  try {
    CollisionModel::build(p.model, path, {"left"}, {geometry::Pose::identity()}, p.safety);
    FAIL() << "a mesh was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("link_4"), std::string::npos) << what;
    EXPECT_NE(what.find("wrist.stl"), std::string::npos) << what;
  }
  std::remove(path.c_str());
  (void)from;
}

TEST(Geometry, UnknownSafetyLinkIsRefused) {
  const auto& p = profile("yam");
  SafetySettings s = p.safety;
  s.fingertip_links = {"finger"};
  EXPECT_THROW(model_of(p, s), std::runtime_error);
}

}  // namespace
}  // namespace gptpolicy::safety
