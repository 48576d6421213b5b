// `gptpolicy run` on the mobile embodiment through the real binary (issue 14): the scripted
// oracle explores for a few decisions under self_history, a second run takes that exploration
// as its history (--history-from, the paper's Case 8), the observation carries the body and the
// four cameras, and a tabletop task on the mobile robot is refused before anything is written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

int sh(const std::string& cmd) { return gptpolicy::testing::run_command(cmd).exit_code; }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

std::string run(const fs::path& out, const std::string& extra) {
  return std::string(GPTPOLICY_BINARY) +
         " run --task movable_exploration --robot kino_lowres --seed 0 --context self_history "
         "--video-fps 0 " +
         extra + " --out " + out.string() + " > " + out.string() + ".log 2>&1";
}

TEST(KinoRun, AnExplorationRunIsTheNextRunsHistory) {
  const fs::path first = gptpolicy::test::fresh_temp_dir("kino_history_first");
  ASSERT_EQ(sh(run(first, "--policy scripted --max-decisions 4")), 0);
  const json protocol = read_json(first / "protocol.json");
  EXPECT_EQ(protocol["context"], "self_history");
  EXPECT_NE(protocol["instruction"].get<std::string>().find("earlier exploration"),
            std::string::npos);
  // The body's tools are offered and the first observation shows the body and four cameras.
  std::vector<std::string> tools;
  for (const auto& t : protocol["tools"]) tools.push_back(t["name"]);
  for (const char* t : {"move_base", "turn_head", "move_waist"})
    EXPECT_NE(std::find(tools.begin(), tools.end(), t), tools.end()) << t;
  std::ifstream events(first / "events.jsonl");
  std::string line;
  bool observed = false;
  int body_moves = 0;
  while (std::getline(events, line)) {
    const json e = json::parse(line);
    if (e["type"] == "observation" && !observed) {
      observed = true;
      const json& env = e["envelope"];
      EXPECT_TRUE(env["extra"]["body"].contains("base_yaw")) << env["extra"].dump();
      EXPECT_EQ(env["images"].size(), 4u);
      EXPECT_EQ(env["images"][0]["width"], 640);
      EXPECT_TRUE(e["cameras"].contains("head"));
    }
    if (e["type"] == "tool_result" && e["result"]["tool"] == "move_base" &&
        e["result"]["status"] == "executed")
      ++body_moves;
  }
  EXPECT_TRUE(observed);
  EXPECT_GE(body_moves, 2);  // the oracle drove twice in its first four decisions
  EXPECT_EQ(read_json(first / "status.json")["outcome"], "failure");  // not finished in 4

  const fs::path second = gptpolicy::test::fresh_temp_dir("kino_history_second");
  ASSERT_EQ(sh(run(second, "--policy noop --history-from " + first.string())), 0);
  EXPECT_EQ(read_json(second / "config.json")["history_from"], first.string());
  EXPECT_TRUE(read_json(second / "protocol.json")["references"].contains("history_from"));
  for (const auto& p : {first, second}) {
    fs::remove_all(p);
    fs::remove(p.string() + ".log");
  }
}

TEST(KinoRun, ATaskOfAnotherSceneIsRefusedBeforeAnythingIsWritten) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("kino_wrong_scene");
  fs::remove_all(out);
  const std::string cmd = std::string(GPTPOLICY_BINARY) +
                          " run --task arrange_t_shape --robot kino --policy noop --out " +
                          out.string() + " > " + out.string() + ".log 2>&1";
  EXPECT_EQ(sh(cmd), 2);
  EXPECT_FALSE(fs::exists(out));
  std::ifstream log(out.string() + ".log");
  const std::string text((std::istreambuf_iterator<char>(log)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("--robot"), std::string::npos) << text;
  EXPECT_NE(text.find("tabletop"), std::string::npos) << text;
  const std::string back = std::string(GPTPOLICY_BINARY) +
                           " run --task movable_exploration --robot yam --policy noop --out " +
                           out.string() + " > " + out.string() + ".log 2>&1";
  EXPECT_EQ(sh(back), 2);
  EXPECT_FALSE(fs::exists(out));
  fs::remove(out.string() + ".log");
}

}  // namespace
