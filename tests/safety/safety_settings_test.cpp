#include "gptpolicy/safety/safety_settings.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace gptpolicy::safety {
namespace {

using nlohmann::json;

// The error message of parsing `section`, or "" when it parses.
std::string error_of(const json& section) {
  try {
    parse_safety_settings(section, "test.json");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

json table() {
  return {{"name", "table"},
          {"shape", "box"},
          {"pose_xyzquat", {0.3, 0, -0.02, 0, 0, 0, 1}},
          {"half_extents", {0.45, 0.65, 0.02}},
          {"contact_zone", true}};
}

TEST(SafetySettings, MissingOrNullSectionGivesTheDefaults) {
  const auto s = parse_safety_settings(json(), "x");
  EXPECT_TRUE(s.enabled);
  EXPECT_DOUBLE_EQ(s.min_separation_m, 0.01);
  EXPECT_DOUBLE_EQ(s.near_miss_m, 0.03);
  EXPECT_DOUBLE_EQ(s.hard_margin_m, 0.003);
  EXPECT_TRUE(s.obstacles.empty());
}

TEST(SafetySettings, AFullSectionIsRead) {
  const json j = {{"min_separation_m", 0.02},
                  {"fingertip_links", {"link_6"}},
                  {"mounted_links", {"base"}},
                  {"obstacles", {table()}},
                  {"workspace", {{"left", {{"min_xyz", {-1, -1, 0}}, {"max_xyz", {1, 1, 1}}}}}}};
  const auto s = parse_safety_settings(j, "x");
  EXPECT_DOUBLE_EQ(s.min_separation_m, 0.02);
  ASSERT_EQ(s.obstacles.size(), 1u);
  EXPECT_TRUE(s.obstacles[0].contact_zone);
  EXPECT_DOUBLE_EQ(s.obstacles[0].half_extents.y(), 0.65);
  EXPECT_DOUBLE_EQ(s.workspace.at("left").max_xyz.z(), 1.0);
}

TEST(SafetySettings, EveryKindOfErrorNamesTheOriginAndTheField) {
  struct Case {
    json section;
    std::string field;
  };
  json sphere_no_radius = {
      {"name", "s"}, {"shape", "sphere"}, {"pose_xyzquat", {0, 0, 0, 0, 0, 0, 1}}};
  json cyl_no_length = sphere_no_radius;
  cyl_no_length["shape"] = "cylinder";
  cyl_no_length["radius_m"] = 0.1;
  json bad_quat = table();
  bad_quat["pose_xyzquat"] = {0, 0, 0, 0, 0, 0, 0};
  json negative = table();
  negative["half_extents"] = {0.1, -0.1, 0.1};
  json unknown_shape = table();
  unknown_shape["shape"] = "mesh";
  json extra_key = table();
  extra_key["colour"] = "red";
  const std::vector<Case> cases = {
      {json::array(), "safety"},                                   // not an object
      {{{"min_separation_m", "1cm"}}, "safety.min_separation_m"},  // wrong type
      {{{"near_miss_m", -0.1}}, "safety.near_miss_m"},             // out of range
      {{{"max_tcp_travel_m", 0}}, "safety.max_tcp_travel_m"},      // must be > 0
      {{{"min_separation_m", std::numeric_limits<double>::quiet_NaN()}},
       "safety.min_separation_m"},                                  // non-finite
      {{{"enabled", 1}}, "safety.enabled"},                         // not a boolean
      {{{"hard_margin_m", 0.05}}, "safety.hard_margin_m"},          // above min_sep
      {{{"margin", 0.01}}, "safety.margin"},                        // unknown key
      {{{"fingertip_links", "link_6"}}, "safety.fingertip_links"},  // not an array
      {{{"mounted_links", {""}}}, "safety.mounted_links"},          // empty name
      {{{"obstacles", table()}}, "safety.obstacles"},               // not an array
      {{{"obstacles", {unknown_shape}}}, "safety.obstacles[0].shape"},
      {{{"obstacles", {extra_key}}}, "safety.obstacles[0].colour"},
      {{{"obstacles", {sphere_no_radius}}}, "safety.obstacles[0].radius_m"},
      {{{"obstacles", {cyl_no_length}}}, "safety.obstacles[0].length_m"},
      {{{"obstacles", {bad_quat}}}, "safety.obstacles[0].pose_xyzquat"},
      {{{"obstacles", {negative}}}, "safety.obstacles[0].half_extents"},
      {{{"obstacles", {table(), table()}}}, "safety.obstacles[1].name"},  // twice
      {{{"workspace", {{"left", {{"min_xyz", {0, 0, 0}}}}}}}, "safety.workspace.left"},
      {{{"workspace", {{"left", {{"min_xyz", {0, 0, 1}}, {"max_xyz", {1, 1, 1}}}}}}},
       "safety.workspace.left"},  // min not below max
      {{{"workspace", {{"left", {{"min_xyz", {0, 0}}, {"max_xyz", {1, 1, 1}}}}}}},
       "safety.workspace.left.min_xyz"},
  };
  for (const auto& c : cases) {
    const std::string e = error_of(c.section);
    EXPECT_EQ(e.rfind("test.json: " + c.field + ":", 0), 0u) << c.section.dump() << " -> " << e;
  }
}

}  // namespace
}  // namespace gptpolicy::safety
