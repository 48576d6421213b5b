// `gptpolicy tasks` (text and --json), `gptpolicy tasks references` and `gptpolicy run` with a
// task's own reference, through the real binary; the files are checked with context/'s loaders.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

using gptpolicy::testing::run_binary;
using nlohmann::json;
namespace fs = std::filesystem;

const fs::path kAssets = fs::path(GPTPOLICY_SOURCE_DIR) / "assets";

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

TEST(TasksCommand, JsonDescribesEveryTaskFile) {
  const auto r = run_binary("tasks --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json all = json::parse(r.out, nullptr, false);
  ASSERT_TRUE(all.is_array()) << r.out;
  std::set<std::string> files, listed;
  for (const auto& e : fs::directory_iterator(kAssets / "tasks"))
    if (e.path().extension() == ".json") files.insert(e.path().stem().string());
  for (const auto& t : all) {
    ASSERT_TRUE(t.is_object());
    const std::string id = t["id"].get<std::string>();
    listed.insert(id);
    const json file = read_json(kAssets / "tasks" / (id + ".json"));
    EXPECT_EQ(t["title"], file.value("title", id)) << id;
    EXPECT_EQ(t["instructions"]["none"], file["instructions"]["none"]) << id;
    for (const char* key : {"conditions", "instructions", "success", "progress", "thresholds",
                            "references", "oracle", "kind"})
      EXPECT_TRUE(t.contains(key)) << id << " " << key;
  }
  EXPECT_EQ(listed, files);
}

TEST(TasksCommand, TextShowsOneBlockPerTaskWithEverything) {
  const auto r = run_binary("tasks");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json all = json::parse(run_binary("tasks --json").out);
  // Blocks are separated by a blank line, each starting "id: title".
  std::vector<std::string> blocks;
  std::size_t start = 0;
  while (start < r.out.size()) {
    const auto end = r.out.find("\n\n", start);
    blocks.push_back(
        r.out.substr(start, end == std::string::npos ? std::string::npos : end - start + 1));
    if (end == std::string::npos) break;
    start = end + 2;
  }
  ASSERT_EQ(blocks.size(), all.size()) << r.out;
  for (std::size_t i = 0; i < all.size(); ++i) {
    const json& t = all[i];
    const std::string& b = blocks[i];
    const std::string id = t["id"].get<std::string>();
    EXPECT_EQ(b.rfind(id + ": " + t["title"].get<std::string>() + "\n", 0), 0u) << b;
    for (const auto& c : t["conditions"])
      EXPECT_NE(b.find(c.get<std::string>()), std::string::npos) << id;
    for (const auto& [condition, text] : t["instructions"].items())
      EXPECT_NE(b.find("    " + condition + ": " + text.get<std::string>() + "\n"),
                std::string::npos)
          << id << " " << condition;
    if (!t["success"].get<std::string>().empty()) {
      EXPECT_NE(b.find("  success: " + t["success"].get<std::string>() + "\n"), std::string::npos)
          << id;
    }
    if (!t["progress"].get<std::string>().empty()) {
      EXPECT_NE(b.find("  progress: " + t["progress"].get<std::string>() + "\n"), std::string::npos)
          << id;
    }
    for (const auto& [name, value] : t["thresholds"].items()) {
      if (name.rfind('$', 0) == 0) {  // a comment of the file, not a threshold
        EXPECT_EQ(b.find(" " + name + "="), std::string::npos) << id << " " << name;
        continue;
      }
      EXPECT_NE(b.find(" " + name + "=" + value.dump()), std::string::npos) << id << " " << name;
    }
    EXPECT_NE(b.find(std::string("  oracle: ") + (t["oracle"].get<bool>() ? "yes" : "no") + "\n"),
              std::string::npos)
        << id;
  }
  // The worked example, against its file.
  const json t_shape = read_json(kAssets / "tasks" / "arrange_t_shape.json");
  EXPECT_NE(r.out.find("arrange_t_shape: " + t_shape["title"].get<std::string>() + "\n"),
            std::string::npos);
  EXPECT_NE(r.out.find("position_tolerance_m=0.015"), std::string::npos);
  EXPECT_NE(r.out.find("  conditions: none, goal_image, human_video\n"), std::string::npos);
}

// A test asset tree: the shipped assets beside a task with recorded references.
class TaskReferenceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = gptpolicy::test::fresh_temp_dir("task_refs");
    assets_ = root_ / "assets";
    cache_ = root_ / "cache";
    fs::create_directories(assets_ / "tasks");
    for (const auto& e : fs::directory_iterator(kAssets))
      if (e.path().filename() != "tasks")
        fs::create_directory_symlink(e.path(), assets_ / e.path().filename());
    for (const auto& e : fs::directory_iterator(kAssets / "tasks"))
      fs::copy_file(e.path(), assets_ / "tasks" / e.path().filename());
    json spec = read_json(kAssets / "tasks" / "arrange_t_shape.json");
    spec["id"] = "t_shape_demo";
    spec["conditions"] = {"goal_image", "robot_video", "robot_video_action"};
    const json ref = {{"seed", 3},
                      {"cameras", {"top", "left_wrist"}},
                      {"keyframes", 4},
                      {"fps", 2},
                      {"max_decisions", 3}};
    spec["references"]["robot_video"] = ref;
    spec["references"]["robot_video_action"] = ref;
    write_task("t_shape_demo", spec);
    ::setenv("GPTPOLICY_ASSETS", assets_.c_str(), 1);
    ::setenv("GPTPOLICY_CACHE_DIR", cache_.c_str(), 1);
  }
  void TearDown() override {
    ::unsetenv("GPTPOLICY_ASSETS");
    ::unsetenv("GPTPOLICY_CACHE_DIR");
    fs::remove_all(root_);
  }
  void write_task(const std::string& id, const json& spec) {
    std::ofstream(assets_ / "tasks" / (id + ".json")) << spec.dump(2);
  }
  // Entries of the reference cache, temporaries included.
  std::vector<fs::path> cache_entries() const {
    std::vector<fs::path> out;
    if (fs::exists(cache_ / "task_references"))
      for (const auto& e : fs::directory_iterator(cache_ / "task_references"))
        out.push_back(e.path());
    return out;
  }
  fs::path root_, assets_, cache_;
};

std::set<std::string> image_hashes(const gptpolicy::context::Demonstration& d) {
  std::set<std::string> out;
  for (const auto& k : d.keyframes)
    for (const auto& [camera, file] : k.images)
      out.insert(camera + ":" + gptpolicy::context::file_content_hash(d.dir / file));
  return out;
}

TEST_F(TaskReferenceTest, ARunMakesTheReferenceOnceAndBothModesShareItsImages) {
  const fs::path run1 = root_ / "run1", run2 = root_ / "run2";
  const auto r1 = run_binary(
      "run --task t_shape_demo --context robot_video_action --policy noop "
      "--max-decisions 1 --video-fps 0 --out " +
          run1.string(),
      "", true);
  ASSERT_EQ(r1.exit_code, 0) << r1.out;
  EXPECT_NE(r1.out.find("task reference: recording t_shape_demo seed 3"), std::string::npos)
      << r1.out;
  const auto entries = cache_entries();
  ASSERT_EQ(entries.size(), 1u);  // no temporary left beside it
  const fs::path entry = entries.front();
  EXPECT_TRUE(fs::is_regular_file(entry / "reference.json"));
  const json rec = read_json(entry / "recording" / "recording.json");
  EXPECT_EQ(rec["seed"], 3);
  EXPECT_EQ(rec["cameras"], json({"top", "left_wrist"}));
  EXPECT_EQ(rec["decisions"], 3);
  EXPECT_FALSE(fs::exists(entry / "recording" / "video" / "right_wrist.mp4"));

  const auto video = gptpolicy::context::load_demonstration(entry / "video");
  const auto action = gptpolicy::context::load_demonstration(entry / "video_action");
  EXPECT_FALSE(video.has_actions());
  EXPECT_TRUE(action.has_actions());
  EXPECT_EQ(video.cameras, (std::vector<std::string>{"top", "left_wrist"}));
  ASSERT_GE(video.keyframes.size(), 2u);
  EXPECT_LE(video.keyframes.size(), 4u);
  ASSERT_EQ(video.keyframes.size(), action.keyframes.size());
  for (std::size_t i = 0; i < video.keyframes.size(); ++i)
    EXPECT_DOUBLE_EQ(video.keyframes[i].t_s, action.keyframes[i].t_s);
  EXPECT_EQ(image_hashes(video), image_hashes(action));

  const json p1 = read_json(run1 / "protocol.json");
  const json& d1 = p1["references"]["demonstrations"][0];
  EXPECT_EQ(d1["origin"], "task");
  EXPECT_EQ(d1["preparation"], "new");
  EXPECT_EQ(d1["mode"], "video+action");
  EXPECT_EQ(d1["keyframes"], action.keyframes.size());
  EXPECT_TRUE(fs::is_regular_file(run1 / "inputs" / "task_reference" / "demo.json"));

  // The other robot mode finds the same entry.
  const auto r2 = run_binary(
      "run --task t_shape_demo --context robot_video --policy noop "
      "--max-decisions 1 --video-fps 0 --out " +
          run2.string(),
      "", true);
  ASSERT_EQ(r2.exit_code, 0) << r2.out;
  EXPECT_EQ(r2.out.find("task reference: recording"), std::string::npos) << r2.out;
  EXPECT_EQ(cache_entries().size(), 1u);
  const json p2 = read_json(run2 / "protocol.json");
  const json& d2 = p2["references"]["demonstrations"][0];
  EXPECT_EQ(d2["preparation"], "cached");
  EXPECT_EQ(d2["mode"], "video");

  // `tasks references` prints the same paths without making anything.
  const auto refs = run_binary("tasks references --task t_shape_demo", "", true);
  ASSERT_EQ(refs.exit_code, 0) << refs.out;
  EXPECT_NE(refs.out.find("t_shape_demo\trobot_video\t" + (entry / "video").string() + "\n"),
            std::string::npos)
      << refs.out;
  EXPECT_NE(refs.out.find("t_shape_demo\trobot_video_action\t" + (entry / "video_action").string()),
            std::string::npos)
      << refs.out;
  EXPECT_NE(refs.out.find("t_shape_demo\tgoal_image\t"), std::string::npos);
  EXPECT_EQ(refs.out.find("task reference: recording"), std::string::npos);

  // A changed task file is another reference.
  json spec = read_json(assets_ / "tasks" / "t_shape_demo.json");
  spec["references"]["robot_video"]["keyframes"] = 3;
  write_task("t_shape_demo", spec);
  const auto again = run_binary("tasks references --task t_shape_demo", "", true);
  ASSERT_EQ(again.exit_code, 0) << again.out;
  EXPECT_EQ(cache_entries().size(), 3u) << again.out;  // robot_video's and robot_video_action's
}

TEST_F(TaskReferenceTest, AConditionWithoutAReferenceIsRefusedBeforeAnythingIsWritten) {
  const fs::path run = root_ / "run";
  // arrange_t_shape lists no robot demonstration (its human_video one: human_reference_test).
  for (const char* c : {"robot_video", "robot_video_action"}) {
    const auto r = run_binary(std::string("run --task arrange_t_shape --context ") + c +
                                  " --policy noop --out " + run.string(),
                              "", true);
    EXPECT_EQ(r.exit_code, 2) << c << ": " << r.out;
    EXPECT_NE(r.out.find("arrange_t_shape has no"), std::string::npos) << r.out;
    EXPECT_FALSE(fs::exists(run)) << c;
  }
  // A malformed entry is named, and neither a run nor a cache entry appears.
  json spec = read_json(assets_ / "tasks" / "t_shape_demo.json");
  spec["references"]["robot_video"]["fps"] = 0;
  spec["references"]["robot_video_action"]["cameras"] = {"top", "ceiling"};
  write_task("t_shape_demo", spec);
  const auto fps = run_binary(
      "run --task t_shape_demo --context robot_video --policy noop --out " + run.string(), "",
      true);
  EXPECT_EQ(fps.exit_code, 2) << fps.out;
  EXPECT_NE(fps.out.find("references.robot_video.fps"), std::string::npos) << fps.out;
  const auto cam = run_binary(
      "run --task t_shape_demo --context robot_video_action --policy noop "
      "--out " +
          run.string(),
      "", true);
  EXPECT_EQ(cam.exit_code, 2) << cam.out;
  EXPECT_NE(cam.out.find("ceiling"), std::string::npos) << cam.out;
  // A refused option is reported before the reference is made.
  const auto bad = run_binary(
      "run --task t_shape_demo --context robot_video_action --policy replay "
      "--out " +
          run.string(),
      "", true);
  EXPECT_EQ(bad.exit_code, 2) << bad.out;
  EXPECT_NE(bad.out.find("--replay"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(run));
  for (const auto& e : cache_entries()) ADD_FAILURE() << "left in the cache: " << e;
}

TEST_F(TaskReferenceTest, CtrlCDuringTheRecordingLeavesNoCacheEntry) {
  json spec = read_json(assets_ / "tasks" / "t_shape_demo.json");
  spec["references"]["robot_video"]["max_decisions"] = 40;
  write_task("t_shape_demo", spec);
  const fs::path log = root_ / "log.txt";
  const std::string cmd = std::string(GPTPOLICY_BINARY) +
                          " tasks references --task t_shape_demo > " + log.string() + " 2>&1";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::setpgid(0, 0);
    ::execl("/bin/sh", "sh", "-c", ("exec " + cmd).c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Interrupt once the scripted episode is under way.
  bool started = false;
  for (int i = 0; i < 1200 && !started; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    std::ifstream in(log);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    started = text.find("demo record: decision 2") != std::string::npos;
  }
  ::kill(pid, SIGINT);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(started);
  std::ifstream in(log);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_TRUE(WIFEXITED(status)) << text;
  EXPECT_NE(WEXITSTATUS(status), 0) << text;
  EXPECT_NE(text.find("interrupted"), std::string::npos) << text;
  for (const auto& e : cache_entries()) ADD_FAILURE() << "left in the cache: " << e;
}

}  // namespace
