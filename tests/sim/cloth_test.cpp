#include "gptpolicy/sim/cloth.hpp"

#include <gtest/gtest.h>

#include <tuple>

#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

TEST(Cloth, ATowelPlacedOnTheTableSettlesFlatAndKeepsItsSize) {
  ClothSpec spec;
  SimRobot robot(robot::load_robot_profile("yam"), cloth_xml(spec), {.cameras = false});
  std::mt19937 rng(3);
  geometry::Pose at;
  at.position = {0.35, -0.1, 0.0};
  place_cloth(robot, spec, at, rng);
  robot.step(500);
  const auto nodes = cloth_nodes(robot, spec);
  ASSERT_EQ(nodes.size(), 49u);
  for (const auto& p : nodes) {
    EXPECT_NEAR(p.z(), spec.node_radius_m, 0.002);  // resting on the table top (z = 0)
    EXPECT_NEAR(p.x(), 0.35, spec.width_m() / 2 + 0.005);
  }
  // Opposite corners stay a diagonal apart (the grid neither collapses nor stretches).
  const double diagonal = (nodes.front() - nodes.back()).norm();
  EXPECT_NEAR(diagonal, std::sqrt(2.0) * spec.width_m(), 0.01);
  EXPECT_NEAR(cloth_lowest_z(robot, spec), 0.0, 0.002);
}

TEST(Cloth, SpecRefusesUnknownKeysAndAnEvenCount) {
  EXPECT_THROW(parse_cloth_spec(json{{"colour", 1}}, "towel."), std::runtime_error);
  EXPECT_THROW(parse_cloth_spec(json{{"count", 8}}, "towel."), std::runtime_error);
  try {
    parse_cloth_spec(json{{"spacing_m", -1}}, "towel.");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("towel.spacing_m"), std::string::npos) << e.what();
  }
  const ClothSpec s = parse_cloth_spec(json{{"count", 9}, {"rgba", {1, 0, 0, 1}}}, "towel.");
  EXPECT_EQ(s.count, 9);
  EXPECT_EQ(cloth_root_name(s), "towelB4_4");
}

TEST(Cloth, CondimAndPriorityOfTheNodesReachTheCompiledModel) {
  EXPECT_THROW(parse_cloth_spec(json{{"condim", 5}}, "towel."), std::runtime_error);
  EXPECT_THROW(parse_cloth_spec(json{{"priority", -1}}, "towel."), std::runtime_error);
  EXPECT_THROW(parse_cloth_spec(json{{"priority", "high"}}, "towel."), std::runtime_error);
  const ClothSpec plain;
  const ClothSpec tuned = parse_cloth_spec(json{{"condim", 4}, {"priority", 1}}, "towel.");
  for (const auto& [spec, condim, priority] : {std::tuple{plain, 3, 0}, std::tuple{tuned, 4, 1}}) {
    SimRobot robot(robot::load_robot_profile("yam"), cloth_xml(spec), {.cameras = false});
    const mjModel* m = robot.model();
    int nodes = 0;
    for (const int b : cloth_node_bodies(m, spec))
      for (int g = m->body_geomadr[b]; g < m->body_geomadr[b] + m->body_geomnum[b]; ++g) {
        ++nodes;
        EXPECT_EQ(m->geom_condim[g], condim);
        EXPECT_EQ(m->geom_priority[g], priority);
      }
    EXPECT_EQ(nodes, spec.count * spec.count);
  }
}

}  // namespace
}  // namespace gptpolicy::sim
