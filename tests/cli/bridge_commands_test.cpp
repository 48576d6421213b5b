// `sim serve`, `run --robot-url`, `check --robot-url` and `hardware serve` through the real
// binary (issue 18): a served episode ends as in-process, the pre-flight passes, and every bad
// configuration is refused by its option before anything binds, starts or is written.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using gptpolicy::testing::run_command;

const std::string kBin = GPTPOLICY_BINARY;

// Starts `sim serve ARGS --listen 127.0.0.1:0 --sessions N` in the background; returns the
// shell prefix that waits for its URL into $URL.
std::string serve(const fs::path& dir, const std::string& args, int sessions) {
  // timeout: a server whose client failed still goes away.
  return "(timeout 300 " + kBin + " sim serve " + args + " --listen 127.0.0.1:0 --sessions " +
         std::to_string(sessions) + " > " + (dir / "url").string() + " 2> " + (dir / "serve.log").string() +
         " &) ; for i in $(seq 600); do [ -s " + (dir / "url").string() + " ] && break; sleep 0.1; done; URL=$(head -1 " +
         (dir / "url").string() + "); ";
}

TEST(BridgeCommands, AServedEpisodeEndsAsInProcessAndThePreflightPasses) {
  const fs::path dir = gptpolicy::test::fresh_temp_dir("bridge_cli");
  fs::create_directories(dir);
  const auto r = run_command(serve(dir, "--task remove_reinsert_plug --seed 4", 2) + kBin +
                             " check --robot-url $URL > " + (dir / "check.txt").string() + " 2>&1 && " + kBin +
                             " run --robot-url $URL --policy scripted --video-fps 0 --out " +
                             (dir / "run").string() + " > " + (dir / "run.txt").string() + " 2>&1; echo $?");
  EXPECT_EQ(r.out, "0\n") << run_command("cat " + (dir / "*.txt").string() + " " + (dir / "serve.log").string()).out;
  std::ifstream check(dir / "check.txt");
  const std::string text((std::istreambuf_iterator<char>(check)), {});
  EXPECT_NE(text.find("pre-flight: ok"), std::string::npos) << text;
  std::ifstream cfg_in(dir / "run" / "config.json");
  const json cfg = json::parse(cfg_in);
  EXPECT_EQ(cfg["task"], "remove_reinsert_plug") << "the server's task";
  EXPECT_EQ(cfg["seed"], 4);
  std::ifstream st_in(dir / "run" / "status.json");
  const json st = json::parse(st_in);
  EXPECT_EQ(st["outcome"], "success");
  EXPECT_EQ(st["outcome_source"], "simulator");
  EXPECT_EQ(st["robot_bridge"]["reconnects"], 0);
  // The same seed in-process: the same decisions and simulated time.
  ASSERT_EQ(run_command(kBin + " run --task remove_reinsert_plug --seed 4 --policy scripted --video-fps 0 --out " +
                        (dir / "local").string() + " > /dev/null 2>&1; echo $?")
                .out,
            "0\n");
  std::ifstream lo_in(dir / "local" / "status.json");
  const json lo = json::parse(lo_in);
  EXPECT_EQ(st["decisions"], lo["decisions"]);
  EXPECT_EQ(st["sim_time_s"], lo["sim_time_s"]);
  EXPECT_EQ(st["task_check"], lo["task_check"]);
  fs::remove_all(dir);
}

TEST(BridgeCommands, BadConfigurationsAreRefusedByTheirOptionBeforeAnySideEffect) {
  const fs::path dir = gptpolicy::test::fresh_temp_dir("bridge_cli_bad");
  fs::create_directories(dir);
  // Off loopback without a token: nothing binds.
  auto r = run_command(kBin + " sim serve --listen 0.0.0.0:0 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("needs a shared token"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rc=2"), std::string::npos) << r.out;
  // A token file others can read.
  const fs::path token = dir / "token";
  std::ofstream(token) << "0123456789abcdef-lab\n";
  ::chmod(token.c_str(), 0644);
  r = run_command(kBin + " sim serve --listen 0.0.0.0:0 --token-file " + token.string() + " 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("readable by others"), std::string::npos) << r.out;
  // Nobody at the URL: no run directory.
  r = run_command(kBin + " run --robot-url ws://127.0.0.1:1 --out " + (dir / "never").string() + " 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("--robot-url"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rc=2"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir / "never"));
  r = run_command(kBin + " run --robot-url http://x --out " + (dir / "never").string() + " 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("ws://"), std::string::npos) << r.out;
  r = run_command(kBin + " check --robot-url ws://127.0.0.1:1 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("cannot connect"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rc=1"), std::string::npos) << r.out;
  // hardware serve: a profile without calibrated cameras, a missing camera, an unknown driver.
  r = run_command(kBin + " hardware serve --robot yam --arm left=pipe:true --arm right=pipe:true --camera top=x "
                         "--camera left_wrist=x --camera right_wrist=x 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("camera_calibration"), std::string::npos) << r.out;
  const std::string lab = std::string(GPTPOLICY_SOURCE_DIR) + "/configs/hardware/yam_example.json";
  r = run_command(kBin + " hardware serve --robot " + lab + " --arm left=pipe:true --arm right=pipe:true 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("camera top"), std::string::npos) << r.out;
  r = run_command(kBin + " hardware serve --robot " + lab + " --arm left=can0 --arm right=pipe:true 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("pipe:CMD"), std::string::npos) << r.out;
  r = run_command(kBin + " hardware serve --robot " + lab + " --arm left=arx5:can0 --arm right=pipe:true "
                         "--camera top=x --camera left_wrist=x --camera right_wrist=x 2>&1; echo rc=$?");
  EXPECT_NE(r.out.find("no ARX X5 driver"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rc=2"), std::string::npos) << r.out;
  fs::remove_all(dir);
}

}  // namespace
