// Runs the real binary: `gptpolicy protocol validate` reads stdin and answers on stdout.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

struct Result {
  int exit_code;
  std::string out;
};

Result run(const std::string& args, const std::string& input) {
  const auto in = std::filesystem::temp_directory_path() /
                  ("gptpolicy_cli_" + std::to_string(::getpid()) + ".txt");
  std::ofstream(in, std::ios::binary) << input;
  const std::string cmd = std::string(GPTPOLICY_BINARY) + " " + args + " < " + in.string();
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = ::pclose(p);
  std::filesystem::remove(in);
  return {WEXITSTATUS(status), out};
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
