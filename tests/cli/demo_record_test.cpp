// `gptpolicy demo record` through the real binary: flags refused before DIR exists, and one
// short recording whose files are checked independently (ffprobe, the loaders of context/).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/context/demonstration.hpp"
#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace {

using gptpolicy::testing::run_binary;
using nlohmann::json;
namespace fs = std::filesystem;

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

TEST(DemoRecordCommand, RefusesBadFlagsBeforeCreatingTheDirectory) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("demo_record_refused");
  const std::string base = "demo record --task arrange_t_shape --seed 1 --out " + out.string();
  struct Case {
    std::string args, names;
  };
  for (const Case& c :
       {Case{" --fps 0", "--fps"}, Case{" --fps 500", "--fps"}, Case{" --fps fast", "--fps"},
        Case{" --robot nobody", "--robot"}, Case{" --max-decisions 0", "--max-decisions"},
        Case{" --cameras ceiling", "--cameras"}, Case{" --cameras top,top", "--cameras"},
        Case{" --keyframes 1", "--keyframes"}, Case{" --keyframes 25", "--keyframes"},
        // Three views hold at most 48 / 3 = 16 keyframes; one view 24.
        Case{" --keyframes 17", "--keyframes"},
        Case{" --cameras top --keyframes 25", "--keyframes"}}) {
    const auto r = run_binary(base + c.args, "", true);
    EXPECT_EQ(r.exit_code, 2) << c.args << ": " << r.out;
    EXPECT_NE(r.out.find(c.names), std::string::npos) << c.args << ": " << r.out;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  const auto no_task =
      run_binary("demo record --task juggle --seed 1 --out " + out.string(), "", true);
  EXPECT_EQ(no_task.exit_code, 2);
  EXPECT_NE(no_task.out.find("--task"), std::string::npos) << no_task.out;
  EXPECT_NE(run_binary("demo record --seed 1 --out " + out.string(), "", true).exit_code, 0);
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  std::ofstream(out / "mine.txt") << "keep";
  const auto busy = run_binary(base, "", true);
  EXPECT_EQ(busy.exit_code, 2);
  EXPECT_NE(busy.out.find("--out"), std::string::npos) << busy.out;
  EXPECT_EQ(std::distance(fs::directory_iterator(out), fs::directory_iterator()), 1);
  fs::remove_all(out);
}

TEST(DemoRecordCommand, RecordsVideosActionsStagesAndAPreparedDemo) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("demo_record");
  const auto r = run_binary(
      "demo record --task arrange_t_shape --seed 1 --fps 2 "
      "--max-decisions 8 --out " +
          out.string(),
      "", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;

  const json rec = read_json(out / "recording.json");
  ASSERT_TRUE(rec.is_object());
  EXPECT_EQ(rec["task"], "arrange_t_shape");
  EXPECT_EQ(rec["seed"], 1);
  EXPECT_EQ(rec["robot"], "yam");
  EXPECT_EQ(rec["fps"], 2.0);
  ASSERT_TRUE(rec["cameras"].is_array());
  ASSERT_FALSE(rec["cameras"].empty());
  ASSERT_TRUE(rec["video_start_s"].is_number());
  ASSERT_TRUE(rec["frame_times_s"].is_array());
  EXPECT_TRUE(rec["outcome"] == "success" || rec["outcome"] == "failure");
  for (const auto& camera : rec["cameras"]) {
    const fs::path mp4 = out / "video" / (camera.get<std::string>() + ".mp4");
    ASSERT_TRUE(fs::exists(mp4)) << mp4;
    const std::string cmd =
        "ffprobe -v error -count_frames -select_streams v:0 -show_entries "
        "stream=codec_name,nb_read_frames -of csv=p=0 " +
        mp4.string();
    FILE* p = ::popen(cmd.c_str(), "r");
    char buf[256] = {};
    const size_t n = std::fread(buf, 1, sizeof buf - 1, p);
    ::pclose(p);
    EXPECT_EQ(std::string(buf, n), "h264," + std::to_string(rec["frame_times_s"].size()) + "\n");
  }

  const auto log = gptpolicy::context::load_action_log(out / "actions.jsonl");
  ASSERT_GT(log.rows.size(), 10u);
  for (std::size_t i = 1; i < log.rows.size(); ++i) EXPECT_GT(log.rows[i].t_s, log.rows[i - 1].t_s);
  EXPECT_LE(log.rows.front().t_s, rec["video_start_s"].get<double>());

  const json stages = read_json(out / "stages.json");
  ASSERT_TRUE(stages.is_array());
  EXPECT_EQ(stages.size(), 8u);

  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.source, "robot");
  EXPECT_FALSE(demo.keyframes.empty());
  EXPECT_EQ(demo.cameras.front(), "top");
  fs::remove_all(out);
}

TEST(DemoRecordCommand, RecordsOnlyTheCamerasAskedForAndAimsAtTheKeyframeCount) {
  const fs::path out = gptpolicy::test::fresh_temp_dir("demo_record_cameras");
  const auto r = run_binary(
      "demo record --task arrange_t_shape --seed 2 --fps 2 --max-decisions 6 "
      "--cameras left_wrist,top --keyframes 3 --out " +
          out.string(),
      "", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const json rec = read_json(out / "recording.json");
  // The simulator's order, whatever the order asked.
  EXPECT_EQ(rec["cameras"], json({"top", "left_wrist"}));
  EXPECT_TRUE(fs::exists(out / "video" / "top.mp4"));
  EXPECT_TRUE(fs::exists(out / "video" / "left_wrist.mp4"));
  EXPECT_FALSE(fs::exists(out / "video" / "right_wrist.mp4"));
  const auto demo = gptpolicy::context::load_demonstration(out);
  EXPECT_EQ(demo.cameras, (std::vector<std::string>{"top", "left_wrist"}));
  EXPECT_GE(demo.keyframes.size(), 2u);
  EXPECT_LE(demo.keyframes.size(), 3u);
  for (const auto& k : demo.keyframes) {
    EXPECT_EQ(k.images.size(), 2u);
    EXPECT_FALSE(k.images.count("right_wrist"));
  }
  fs::remove_all(out);
}

}  // namespace
