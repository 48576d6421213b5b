#include "gptpolicy/protocol/catalog.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

TEST(Catalog, BuiltinHasThePaperToolsForBothEmbodiments) {
  const std::vector<std::string> expected = {"move_to",     "move_eef_chunk", "set_gripper",
                                             "check_path",  "locate_point",   "done",
                                             "give_up"};
  for (auto e : {Embodiment::bimanual, Embodiment::single}) {
    const auto& c = ToolCatalog::builtin(e);
    EXPECT_EQ(c.names(), expected);
    for (const auto& t : c.tools()) {
      EXPECT_FALSE(t.description.empty()) << t.name;
      EXPECT_EQ(t.parameters["type"], "object") << t.name;
      EXPECT_EQ(t.parameters["additionalProperties"], false) << t.name;
      EXPECT_FALSE(t.parameters.dump().find("$ref") != std::string::npos) << t.name;
    }
  }
}

TEST(Catalog, BimanualTargetsAreLeftRightNullablePoses) {
  const auto& c = ToolCatalog::builtin(Embodiment::bimanual);
  const json& target = c.find("move_to")->parameters["properties"]["target"];
  EXPECT_EQ(target["required"], json({"left", "right"}));
  const json& left = target["properties"]["left"];
  ASSERT_TRUE(left.contains("anyOf"));
  EXPECT_EQ(left["anyOf"][1]["type"], "null");
  EXPECT_EQ(left["anyOf"][0]["properties"]["pose_xyzquat"]["minItems"], 7);
  const auto& single = ToolCatalog::builtin(Embodiment::single);
  EXPECT_EQ(single.find("move_to")->parameters["properties"]["target"]["type"], "object");
  EXPECT_TRUE(single.find("set_gripper")->parameters["properties"].contains("gripper"));
}

TEST(Catalog, ProviderViewHasNoExtensionKeys) {
  const std::string text = ToolCatalog::builtin(Embodiment::bimanual).to_json().dump();
  EXPECT_EQ(text.find("x-"), std::string::npos);
  EXPECT_EQ(text.find("$comment"), std::string::npos);
}

TEST(Catalog, BrokenCatalogIsAClearConfigurationError) {
  const auto dir = std::filesystem::temp_directory_path() / "gptpolicy_catalog_test";
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy(asset_dir() / "tools", dir, std::filesystem::copy_options::recursive);
  std::ofstream(dir / "move_to.json") << "{ not json";
  try {
    ToolCatalog::load(dir, Embodiment::bimanual);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("move_to.json"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Catalog, EmbodimentNamesAndArms) {
  EXPECT_EQ(embodiment_from_string("single"), Embodiment::single);
  EXPECT_THROW(embodiment_from_string("tri"), std::invalid_argument);
  EXPECT_EQ(arm_names(Embodiment::bimanual), (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(arm_names(Embodiment::single).size(), 1u);
}

}  // namespace
}  // namespace gptpolicy::protocol
