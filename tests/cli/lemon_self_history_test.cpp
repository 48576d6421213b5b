// `gptpolicy run` of Lemon To Pink Plate under self_history through the real binary: the task's
// own condition needs no reference, takes the self_history instruction, and a second run takes
// the first one's history.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/temp_dir.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

int sh(const std::string& cmd) { return WEXITSTATUS(std::system(cmd.c_str())); }

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

std::string run(const fs::path& out, const std::string& extra) {
  return std::string(GPTPOLICY_BINARY) +
         " run --task lemon_to_pink_plate --seed 0 --policy noop --context self_history "
         "--video-fps 0 " +
         extra + " --out " + out.string() + " > " + out.string() + ".log 2>&1";
}

TEST(LemonSelfHistory, RunsWithItsOwnInstructionAndAnEarlierRunsHistory) {
  const fs::path first = gptpolicy::test::fresh_temp_dir("lemon_history_first");
  ASSERT_EQ(sh(run(first, "")), 0);
  const json protocol = read_json(first / "protocol.json");
  EXPECT_EQ(protocol["context"], "self_history");
  const std::string instruction = protocol["instruction"].get<std::string>();
  EXPECT_NE(instruction.find("Explore the scene"), std::string::npos) << instruction;
  EXPECT_EQ(read_json(first / "status.json")["outcome"], "failure");  // noop leaves the towel

  const fs::path second = gptpolicy::test::fresh_temp_dir("lemon_history_second");
  ASSERT_EQ(sh(run(second, "--history-from " + first.string())), 0);
  EXPECT_EQ(read_json(second / "config.json")["history_from"], first.string());
  EXPECT_TRUE(read_json(second / "protocol.json")["references"].contains("history_from"));
  for (const auto& p : {first, second}) {
    fs::remove_all(p);
    fs::remove(p.string() + ".log");
  }
}

}  // namespace
