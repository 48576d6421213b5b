#include "gptpolicy/protocol/catalog.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

TEST(Catalog, BuiltinHasThePaperToolsForBothEmbodiments) {
  const std::vector<std::string> expected = {
      "move_to", "move_eef_chunk", "set_gripper", "check_path", "locate_point", "done", "give_up"};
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

// A copy of assets/tools/ in which one file is replaced by text; load's error message or "".
std::string load_error_with(const std::string& file, const std::string& text,
                            Embodiment e = Embodiment::bimanual) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("gptpolicy_catalog_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  std::filesystem::copy(asset_dir() / "tools", dir, std::filesystem::copy_options::recursive);
  std::ofstream(dir / file) << text;
  std::string message;
  try {
    ToolCatalog::load(dir, e);
  } catch (const std::runtime_error& err) {
    message = err.what();
  }
  std::filesystem::remove_all(dir);
  return message;
}

// locate_point.json with its bimanual reference_step schema replaced.
std::string locate_point_with_step(const json& step_schema) {
  std::ifstream in(asset_dir() / "tools" / "locate_point.json");
  json tool = json::parse(in);
  tool["parameters"]["bimanual"]["properties"]["reference_step"] = step_schema;
  return tool.dump();
}

TEST(Catalog, UnknownKeywordIsRefusedNamingFileToolAndKeyword) {
  const std::string e = load_error_with(
      "locate_point.json",
      locate_point_with_step({{"type", "integer"}, {"minimun", 0}, {"maximum", 10}}));
  EXPECT_NE(e.find("locate_point.json"), std::string::npos) << e;
  EXPECT_NE(e.find("tool locate_point"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown keyword \"minimun\""), std::string::npos) << e;
  EXPECT_NE(e.find("properties.reference_step"), std::string::npos) << e;
  // A typo in a shared piece names defs.json.
  std::ifstream in(asset_dir() / "tools" / "defs.json");
  json defs = json::parse(in);
  defs["$defs"]["opening"]["maximun"] = 1;
  const std::string d = load_error_with("defs.json", defs.dump());
  EXPECT_NE(d.find("defs.json"), std::string::npos) << d;
  // nullable_opening uses opening and comes first in key order: either names the typo.
  EXPECT_NE(d.find("opening"), std::string::npos) << d;
  EXPECT_NE(d.find("$defs."), std::string::npos) << d;
  EXPECT_NE(d.find("\"maximun\""), std::string::npos) << d;
}

TEST(Catalog, IntegerFieldsNeedBoundsWithinInt) {
  EXPECT_NE(load_error_with("locate_point.json",
                            locate_point_with_step({{"type", "integer"}, {"minimum", 0}}))
                .find("needs \"maximum\""),
            std::string::npos);
  EXPECT_NE(load_error_with(
                "locate_point.json",
                locate_point_with_step({{"type", "integer"}, {"minimum", 0}, {"maximum", 3e9}}))
                .find("maximum: must lie within"),
            std::string::npos);
  // Every integer of the shipped catalog is bounded (load would throw otherwise).
  for (auto e : {Embodiment::bimanual, Embodiment::single})
    EXPECT_NO_THROW(ToolCatalog::load(asset_dir() / "tools", e));
}

TEST(Catalog, KeywordValuesOfTheWrongTypeAndUnknownReasonCodesAreRefused) {
  for (const json& bad : {json{{"type", "integr"}, {"minimum", 0}, {"maximum", 1}},
                          json{{"type", "integer"}, {"minimum", "0"}, {"maximum", 1}},
                          json{{"type", "array"}, {"minItems", -1}},
                          json{{"type", "string"}, {"x-empty-reason", "empty_notes"}},
                          json{{"type", "object"}, {"additionalProperties", true}},
                          json{{"anyOf", json::array()}}, json{{"enum", 3}}, json(5)}) {
    const std::string e = load_error_with("locate_point.json", locate_point_with_step(bad));
    EXPECT_NE(e.find("reference_step"), std::string::npos) << bad << ": " << e;
  }
}

TEST(Catalog, WrongShapesOfToolFilesAreClearErrorsNotJsonExceptions) {
  for (const std::string bad :
       {R"({"name": 5, "parameters": {}})", R"({"name": "move_to"})",
        R"({"name": "move_to", "parameters": []})",
        R"({"name": "move_to", "description": 3, "parameters": {"bimanual": {}}})",
        R"({"name": "move_to", "parameters": {"bimanual": "tri"}})",
        R"({"name": "move_to", "parameters": {"bimanual": {"$ref": 3}}})", "[]"}) {
    const std::string e = load_error_with("move_to.json", bad);
    EXPECT_NE(e.find("move_to.json"), std::string::npos) << bad << ": " << e;
  }
  EXPECT_NE(load_error_with("catalog.json", R"({"tools": [1]})").find("catalog.json"),
            std::string::npos);
  EXPECT_NE(load_error_with("defs.json", R"({"$defs": []})").find("defs.json"), std::string::npos);
}

TEST(Catalog, EmbodimentNamesAndArms) {
  EXPECT_EQ(embodiment_from_string("single"), Embodiment::single);
  EXPECT_THROW(embodiment_from_string("tri"), std::invalid_argument);
  EXPECT_EQ(arm_names(Embodiment::bimanual), (std::vector<std::string>{"left", "right"}));
  EXPECT_EQ(arm_names(Embodiment::single).size(), 1u);
}

}  // namespace
}  // namespace gptpolicy::protocol
