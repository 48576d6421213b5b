// `gptpolicy demo human` and the human_video task reference through the real binary: flags
// refused before DIR exists, Ctrl+C leaving nothing, a rendered demonstration prepared by
// `demo prepare`, and `run --context human_video` on Arrange T Shape showing the reference made
// from the task file's seed (the files checked with context/'s and perception/'s loaders).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/perception/video.hpp"
#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

using gptpolicy::testing::run_binary;
using gptpolicy::testing::run_command;
using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kAssets = fs::path(GPTPOLICY_SOURCE_DIR) / "assets";

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

// Files and folders beside out that a render may have left (its temporary directory).
int leftovers(const fs::path& out) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    n += e.path().filename().string().rfind("." + out.filename().string(), 0) == 0;
  return n;
}

TEST(DemoHumanCommand, RefusesBadFlagsBeforeCreatingTheDirectory) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("demo_human_refused");
  const std::string task = "demo human --task arrange_t_shape --out " + out.string();
  struct Case {
    std::string args, names;
  };
  for (const Case& c :
       {Case{task + " --seed 1 --fps 0", "--fps"}, Case{task + " --seed 1 --fps 61", "--fps"},
        Case{task + " --seed 1 --fps fast", "--fps"}, Case{task + " --seed 1 --fps nan", "--fps"},
        Case{task + " --seed -1", "--seed"}, Case{task + " --seed 4294967296", "--seed"},
        Case{task + " --seed many", "--seed"}, Case{task + " --seed 1 --robot nobody", "--robot"},
        Case{task, "--seed"},
        Case{"demo human --task juggle --seed 1 --out " + out.string(), "--task"},
        Case{"demo human --seed 1 --out " + out.string(), "--task"},
        Case{"demo human --task arrange_t_shape --seed 1", "--out"}}) {
    const auto r = run_binary(c.args, "", true);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.names), std::string::npos) << c.args << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  // A task without a human demonstration says so and names one that has.
  const auto none =
      run_binary("demo human --task tabletop --seed 1 --out " + out.string(), "", true);
  EXPECT_EQ(none.exit_code, 2) << none.out;
  EXPECT_NE(none.out.find("tabletop has no scripted human demonstration"), std::string::npos)
      << none.out;
  EXPECT_NE(none.out.find("arrange_t_shape"), std::string::npos) << none.out;
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  std::ofstream(out / "mine.txt") << "keep";
  const auto busy = run_binary(task + " --seed 1", "", true);
  EXPECT_EQ(busy.exit_code, 2);
  EXPECT_NE(busy.out.find("--out"), std::string::npos) << busy.out;
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
  fs::remove_all(out);
}

TEST(DemoHumanCommand, CtrlCLeavesNothingBehind) {
  const fs::path root = gptpolicy::test::fresh_temp_dir("demo_human_sigint");
  fs::create_directories(root);
  const fs::path out = root / "demo", log = root / "log.txt";
  // Interrupted once the first tenth of the frames is written.
  const auto r =
      run_command("(" + std::string(GPTPOLICY_BINARY) +
                  " demo human --task arrange_t_shape --seed 1 --fps 20 --out " + out.string() +
                  " 2> " + log.string() + " & pid=$!; while ! grep -q 'frame' " + log.string() +
                  "; do sleep 0.05; if ! kill -0 $pid 2>/dev/null; then break; fi; "
                  "done; kill -INT $pid; wait $pid; echo $?)");
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), {});
  EXPECT_EQ(r.out, "130\n") << text;
  EXPECT_NE(text.find("interrupted"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(out));
  EXPECT_EQ(leftovers(out), 0);
  fs::remove_all(root);
}

TEST(DemoHumanCommand, RendersAVideoThatDemoPrepareTakesAsAHumanDemonstration) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("demo_human");
  const auto r = run_binary(
      "demo human --task arrange_t_shape --seed 3 --fps 3 --out " + out.string(), "", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("demo human: frame"), std::string::npos) << r.out;  // progress
  EXPECT_EQ(leftovers(out), 0);
  const auto video = gptpolicy::perception::index_video(out / "human.mp4");
  EXPECT_EQ(video.width, 640);
  EXPECT_EQ(video.height, 480);
  const json m = read_json(out / "human.json");
  EXPECT_EQ(m["seed"], 3);
  EXPECT_EQ(m["robot"], "yam");
  EXPECT_EQ(static_cast<int>(video.frame_times_s.size()), m["frames"].get<int>());
  EXPECT_GE(video.duration_s, 10.0 - 1.0 / 3);
  EXPECT_LE(video.duration_s, 30.0);

  const fs::path prep = out / "prepared";
  const auto p = run_binary("demo prepare " + (out / "human.mp4").string() +
                                " --source human --stages " + (out / "stages.json").string() +
                                " --max-keyframes 7 --no-cache --out " + prep.string(),
                            "", true);
  ASSERT_EQ(p.exit_code, 0) << p.out;
  const auto demo = gptpolicy::context::load_demonstration(prep);
  EXPECT_EQ(demo.source, "human");
  EXPECT_LE(demo.keyframes.size(), 7u);
  bool noted = false;
  for (const auto& k : demo.keyframes) noted = noted || k.stage.find("block") != std::string::npos;
  EXPECT_TRUE(noted) << "no keyframe carries a stage note of the script";
  fs::remove_all(out);
}

// The shipped assets with Arrange T Shape's human reference at a low frame rate (the seed and
// the keyframe count as shipped), and an empty reference cache.
class HumanReferenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = gptpolicy::test::fresh_temp_dir("human_refs");
    assets_ = root_ / "assets";
    cache_ = root_ / "cache";
    fs::create_directories(assets_ / "tasks");
    for (const auto& e : fs::directory_iterator(kAssets))
      if (e.path().filename() != "tasks")
        fs::create_directory_symlink(e.path(), assets_ / e.path().filename());
    for (const auto& e : fs::directory_iterator(kAssets / "tasks"))
      fs::copy_file(e.path(), assets_ / "tasks" / e.path().filename());
    json spec = read_json(kAssets / "tasks" / "arrange_t_shape.json");
    shipped_ = spec["references"]["human_video"];
    spec["references"]["human_video"]["fps"] = 3;
    std::ofstream(assets_ / "tasks" / "arrange_t_shape.json") << spec.dump(2);
    ::setenv("GPTPOLICY_ASSETS", assets_.c_str(), 1);
    ::setenv("GPTPOLICY_CACHE_DIR", cache_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("GPTPOLICY_ASSETS");
    ::unsetenv("GPTPOLICY_CACHE_DIR");
    fs::remove_all(root_);
  }
  fs::path root_, assets_, cache_;
  json shipped_;
};

TEST_F(HumanReferenceTest, ARunShowsTheHumanVideoMadeFromTheTaskFilesSeed) {
  ASSERT_EQ(shipped_["seed"], 1000);
  ASSERT_GE(shipped_["keyframes"].get<int>(), 6);
  ASSERT_LE(shipped_["keyframes"].get<int>(), 8);
  const fs::path run = root_ / "run";
  const auto r = run_binary(
      "run --task arrange_t_shape --context human_video --policy scripted --seed 0 "
      "--max-decisions 2 --video-fps 0 --out " +
          run.string(),
      "", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("rendering the human demonstration of arrange_t_shape seed 1000"),
            std::string::npos)
      << r.out;
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(cache_ / "task_references"))
    entries.push_back(e.path());
  ASSERT_EQ(entries.size(), 1u);  // no temporary left beside it
  const fs::path entry = entries.front();
  const json human = read_json(entry / "human" / "human.json");
  EXPECT_EQ(human["seed"], 1000);  // the file's, not the episode's 0
  EXPECT_EQ(human["fps"], 3);
  EXPECT_EQ(read_json(entry / "reference.json")["spec"]["source"], "human");

  // What the run was shown: the prepared human video, 6-8 keyframes, as the run keeps it.
  const auto shown = gptpolicy::context::load_demonstration(run / "inputs" / "task_reference");
  EXPECT_EQ(shown.source, "human");
  EXPECT_FALSE(shown.has_actions());
  EXPECT_EQ(shown.cameras.size(), 1u);
  EXPECT_GE(shown.keyframes.size(), 6u);
  EXPECT_LE(shown.keyframes.size(), static_cast<std::size_t>(shipped_["keyframes"].get<int>()));
  const json demo_json = read_json(run / "inputs" / "task_reference" / "demo.json");
  EXPECT_EQ(demo_json["source"], "human");
  const json protocol = read_json(run / "protocol.json");
  // The task file's own instruction for the condition, not the goal image's or the plain one.
  EXPECT_EQ(protocol["instruction"],
            read_json(kAssets / "tasks" / "arrange_t_shape.json")["instructions"]["human_video"]);
  const json& d = protocol["references"]["demonstrations"][0];
  EXPECT_EQ(d["origin"], "task");
  EXPECT_EQ(d["mode"], "human_video");
  EXPECT_EQ(d["preparation"], "new");

  // A second run (another seed) finds it in the cache.
  const auto again = run_binary(
      "run --task arrange_t_shape --context human_video --policy noop --seed 5 "
      "--max-decisions 1 --video-fps 0 --out " +
          (root_ / "run2").string(),
      "", true);
  ASSERT_EQ(again.exit_code, 0) << again.out;
  EXPECT_EQ(again.out.find("rendering the human demonstration"), std::string::npos) << again.out;
  EXPECT_EQ(
      read_json(root_ / "run2" / "protocol.json")["references"]["demonstrations"][0]["preparation"],
      "cached");
}

TEST_F(HumanReferenceTest, AMalformedHumanEntryIsRefusedNamingTheField) {
  json spec = read_json(assets_ / "tasks" / "arrange_t_shape.json");
  for (const auto& [key, value] : {std::pair<std::string, json>{"fps", 0},
                                   {"keyframes", 40},
                                   {"seed", -3},
                                   {"cameras", json::array({"top"})},
                                   {"max_decisions", 3}}) {
    json bad = spec;
    bad["references"]["human_video"][key] = value;
    std::ofstream(assets_ / "tasks" / "arrange_t_shape.json") << bad.dump(2);
    const fs::path run = root_ / "run";
    const auto r = run_binary(
        "run --task arrange_t_shape --context human_video --policy noop --out " + run.string(), "",
        true);
    EXPECT_EQ(r.exit_code, 2) << key << ": " << r.out;
    EXPECT_NE(r.out.find("references.human_video." + key), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(run));
    EXPECT_FALSE(fs::exists(cache_ / "task_references") &&
                 !fs::is_empty(cache_ / "task_references"));
  }
}

}  // namespace
