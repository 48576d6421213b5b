// `gptpolicy motion profile|fk|plan` through the real binary.
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "support/run_binary.hpp"

namespace {

using nlohmann::json;

using gptpolicy::testing::temp_file;

gptpolicy::testing::CommandResult run(const std::string& args, const std::string& input = "") {
  return gptpolicy::testing::run_binary(args, input, true);
}

std::vector<json> lines(const std::string& out) {
  std::vector<json> v;
  size_t start = 0, nl;
  while ((nl = out.find('\n', start)) != std::string::npos) {
    v.push_back(json::parse(out.substr(start, nl - start)));
    start = nl + 1;
  }
  return v;
}

TEST(MotionProfile, OneLineOutPerLineIn) {
  const auto r = run("motion profile",
                     "{\"distance\": 1, \"max_velocity\": 1, \"max_acceleration\": 1, \"max_jerk\": 1}\n"
                     "{\"distance\": -1, \"max_velocity\": 0.6, \"max_acceleration\": 1, \"max_jerk\": 2, "
                     "\"sample_times\": [0, 1.0, 100]}\n"
                     "{\"distance\": 0, \"max_velocity\": 1, \"max_acceleration\": 1, \"max_jerk\": 1}\n");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_NEAR(out[0]["duration"].get<double>(), 3.1748021039, 1e-9);
  EXPECT_NEAR(out[1]["duration"].get<double>(), 2.7666666667, 1e-9);
  ASSERT_EQ(out[1]["samples"].size(), 3u);
  EXPECT_EQ(out[1]["samples"][2], json({100.0, -1.0, 0.0, 0.0}));
  EXPECT_LT(out[1]["samples"][1][2].get<double>(), 0.0);
  EXPECT_EQ(out[2]["duration"], 0.0);
}

TEST(MotionProfile, BadLinesAnswerWithAnErrorAndExitOne) {
  const auto r = run("motion profile",
                     "{\"distance\": 1, \"max_velocity\": 0, \"max_acceleration\": 1, \"max_jerk\": 1}\n"
                     "nonsense\n");
  EXPECT_EQ(r.exit_code, 1);
  const auto out = lines(r.out);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_TRUE(out[0].contains("error"));
  EXPECT_TRUE(out[1].contains("error"));
}

TEST(MotionFk, PrintsBothPoseForms) {
  const auto r = run("motion fk --robot yam --joints 0,1.047,1.047,0,0,0");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = json::parse(r.out);
  EXPECT_EQ(j["pose_xyzquat"].size(), 7u);
  EXPECT_EQ(j["pose_xyzrpy"].size(), 6u);
  EXPECT_GT(j["pose_xyzquat"][0].get<double>(), 0.2);  // in front of the base
  EXPECT_EQ(run("motion fk --robot yam --joints 0,1").exit_code, 2);
  EXPECT_EQ(run("motion fk --robot nosuch --joints 0,0,0,0,0,0").exit_code, 2);
}

TEST(MotionPlan, AcceptsAReachableMoveAndReportsEveryField) {
  const auto fk = json::parse(run("motion fk --robot yam --joints 0,1.047,1.047,0,0,0").out);
  auto pose = fk["pose_xyzquat"];
  pose[0] = pose[0].get<double>() + 0.08;
  const auto state = temp_file("state.json", R"({"left": [0,1.047,1.047,0,0,0], "right": [0,1.047,1.047,0,0,0]})");
  const json req = {{"name", "move_to"},
                    {"arguments",
                     {{"target", {{"left", nullptr}, {"right", {{"pose_xyzquat", pose}}}}},
                      {"note", "forward"}}}};
  const auto request = temp_file("req.json", req.dump());
  const auto r = run("motion plan --robot yam --state " + state.string() + " --request " + request.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = json::parse(r.out);
  EXPECT_TRUE(j["accepted"].get<bool>());
  EXPECT_TRUE(j["reason"].is_null());
  EXPECT_GT(j["duration_s"].get<double>(), 1.0);  // 0.08 m at 0.08 m/s plus ramps
  const auto& right = j["arms"]["right"];
  EXPECT_EQ(right["samples"], 100);
  EXPECT_EQ(right["final_joints"].size(), 6u);
  EXPECT_LE(right["endpoint_error_m"].get<double>(), 1e-4);
  for (const char* k : {"max_ratio_velocity", "max_ratio_acceleration", "max_ratio_jerk"})
    EXPECT_LE(right[k].get<double>(), 1.0) << k;
  EXPECT_FALSE(j["arms"]["left"]["moves"].get<bool>());
}

TEST(MotionPlan, UnreachableTargetIsRefusedAndCheckPathSaysNotExecuted) {
  const auto state = temp_file("state2.json", R"({"left": [0,1.047,1.047,0,0,0], "right": [0,1.047,1.047,0,0,0]})");
  const auto far = temp_file(
      "far.json",
      R"({"name": "check_path", "arguments": {"poses": [{"left": {"pose_xyzquat": [1.2, 0, 0.2, 0, 0.7071, 0, 0.7071]}, "right": null}], "note": "too far"}})");
  const auto r = run("motion plan --robot arx_x5 --state " + state.string() + " --request " + far.string());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = json::parse(r.out);
  EXPECT_FALSE(j["accepted"].get<bool>());
  EXPECT_FALSE(j["executed"].get<bool>());
  EXPECT_EQ(j["arm"], "left");
  EXPECT_EQ(j["segment"], 0);
  EXPECT_EQ(j["reason"].get<std::string>().rfind("ik_", 0), 0u);
  const auto bad = temp_file("bad.json", R"({"name": "move_to", "arguments": {"target": {"left": null, "right": null}, "note": "x"}})");
  const auto b = run("motion plan --robot yam --state " + state.string() + " --request " + bad.string());
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_EQ(json::parse(b.out)["reason"], "empty_motion");
}

}  // namespace
