// Runs the real binary: `gptpolicy protocol validate` reads stdin and answers on stdout.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_binary.hpp"

namespace {

gptpolicy::testing::CommandResult run(const std::string& args, const std::string& input) {
  return gptpolicy::testing::run_binary(args, input);
}

TEST(ProtocolValidate, PrintsTheNormalizedCallAndExitsZero) {
  const auto r = run("protocol validate",
                     "```json\n{\"name\": \"move_to\", \"arguments\": {\"target\": {\"left\": null, "
                     "\"right\": {\"pose_xyzrpy\": [0.3, 0, 0.2, 0, 0, 0]}}, \"note\": \"go\"}}\n```");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["name"], "move_to");
  EXPECT_EQ(j["arguments"]["target"]["right"]["pose_xyzquat"],
            nlohmann::json({0.3, 0, 0.2, 0, 0, 0, 1.0}));
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one JSON object on one line";
}

TEST(ProtocolValidate, PrintsErrorObjectAndExitsOne) {
  const auto r = run("protocol validate", "I think we should move.");
  EXPECT_EQ(r.exit_code, 1);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["error"], "malformed_json");
  EXPECT_FALSE(j["message"].get<std::string>().empty());
}

TEST(ProtocolValidate, EmbodimentSelectsTheCatalog) {
  const std::string single_reply =
      R"({"name": "set_gripper", "arguments": {"gripper": 0.2, "note": "close"}})";
  EXPECT_EQ(run("protocol validate --embodiment single", single_reply).exit_code, 0);
  const auto r = run("protocol validate", single_reply);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "unexpected_field");
  EXPECT_EQ(run("protocol validate --embodiment tri", single_reply).exit_code, 2);
}

TEST(ProtocolValidate, OversizedInputIsTooLargeWithoutBufferingItAll) {
  const auto r = run("protocol validate --max-bytes 100", std::string(5000, ' ') + "{}");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["error"], "too_large");
}

TEST(ProtocolCatalog, PrintsSevenToolsWithoutExtensionKeys) {
  const auto r = run("protocol catalog", "");
  ASSERT_EQ(r.exit_code, 0);
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j.size(), 7u);
  EXPECT_EQ(r.out.find("x-"), std::string::npos);
}

}  // namespace
