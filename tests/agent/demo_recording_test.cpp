// Robot demonstrations recorded from the scripted oracle: flags refused before anything is
// written; one short recording checked independently (MP4s by ffprobe, the action log by its
// loader, gripper changes against the set_gripper notes).
#include "gptpolicy/agent/demo_recording.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/perception/child_process.hpp"
#include "gptpolicy/perception/video.hpp"
#include "gptpolicy/record/video_encoder.hpp"
#include "support/temp_dir.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

DemoRecordingConfig short_config(const fs::path& out) {
  DemoRecordingConfig c;
  c.task = "arrange_t_shape";
  c.seed = 1;
  c.video_fps = 2.0;
  c.action_rate_hz = 30.0;
  c.max_decisions = 8;  // the first block: approach, open, descend, close, transport, release
  c.out = out;
  return c;
}

std::string refused_option(const DemoRecordingConfig& c) {
  try {
    validate_demo_recording(c);
  } catch (const ConfigError& e) {
    return e.option();
  }
  return "(accepted)";
}

TEST(DemoRecording, RefusesBadFlagsBeforeWritingAnything) {
  const fs::path out = test::fresh_temp_dir("demo_refused");
  auto with = [&](auto change) {
    DemoRecordingConfig c = short_config(out);
    change(c);
    return refused_option(c);
  };
  EXPECT_EQ(with([](auto& c) { c.video_fps = 0.0; }), "--fps");
  EXPECT_EQ(with([](auto& c) { c.video_fps = 120.0; }), "--fps");
  EXPECT_EQ(with([](auto& c) { c.video_fps = std::nan(""); }), "--fps");
  EXPECT_EQ(with([](auto& c) { c.action_rate_hz = -1.0; }), "--action-rate");
  EXPECT_EQ(with([](auto& c) { c.max_decisions = 0; }), "--max-decisions");
  EXPECT_EQ(with([](auto& c) { c.task = "juggle"; }), "--task");
  EXPECT_EQ(with([](auto& c) { c.task = "tabletop"; }), "--policy");  // no scripted oracle
  EXPECT_EQ(with([](auto& c) { c.robot = "no_such_robot"; }), "--robot");
  EXPECT_EQ(with([](auto& c) { c.out = ""; }), "--out");
  EXPECT_FALSE(fs::exists(out));
  fs::create_directories(out);
  std::ofstream(out / "keep.txt") << "mine";
  EXPECT_EQ(with([](auto&) {}), "--out");
  EXPECT_EQ(fs::file_size(out / "keep.txt"), 4u);
  fs::remove_all(out);
}

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

void check_episode(const DemoRecording& recording) {
  EXPECT_EQ(recording.result.decisions, 8);
  EXPECT_EQ(recording.result.model_outcome, ModelOutcome::budget);
  EXPECT_GT(recording.result.sim_time_s, 5.0);
}

void check_videos(const fs::path& dir, const DemoRecording& recording,
                  const std::vector<record::VideoResult>& videos) {
  const auto& r = recording;
  ASSERT_FALSE(r.cameras.empty());
  EXPECT_EQ(r.cameras.front(), "top");
  // Frames at 2 per simulated second from the first: the count follows from the clock alone.
  const double span = r.result.sim_time_s;
  EXPECT_NEAR(static_cast<double>(r.frame_times_s.size()), std::floor(span * 2.0) + 1.0, 1.0);
  for (std::size_t k = 1; k < r.frame_times_s.size(); ++k)
    EXPECT_NEAR(r.frame_times_s[k] - r.frame_times_s[0], k / 2.0, 0.01) << k;
  EXPECT_EQ(videos.size(), r.cameras.size());
  for (const auto& camera : r.cameras) {
    const fs::path mp4 = dir / "video" / (camera + ".mp4");
    ASSERT_TRUE(fs::exists(mp4)) << mp4;
    const auto probe = perception::run_program(
        {"ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=codec_name,nb_read_frames", "-of", "csv=p=0", mp4.string()},
        4096, 60.0);
    EXPECT_EQ(probe.out.bytes, "h264," + std::to_string(r.frame_times_s.size()) + "\n") << camera;
  }
  EXPECT_FALSE(fs::exists(dir / "video" / ".parts"));
  // The top view shows the scene, not a blank frame, and indexes at the recorded rate.
  const auto top = perception::index_video(dir / "video" / "top.mp4");
  ASSERT_EQ(top.frame_times_s.size(), r.frame_times_s.size());
  EXPECT_NEAR(top.frame_times_s.back(), (r.frame_times_s.size() - 1) / 2.0, 1e-6);
  const auto frames = perception::decode_video_frames(top, {0}, 640);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_GT(frames[0].image.contrast(), 10.0);
}

void check_action_log(const fs::path& dir, const DemoRecording& recording) {
  const auto log = context::load_action_log(dir / "actions.jsonl");
  ASSERT_GT(log.rows.size(), 10u);
  EXPECT_EQ(static_cast<int>(log.rows.size()), recording.action_rows);
  for (std::size_t i = 1; i < log.rows.size(); ++i) {
    EXPECT_GT(log.rows[i].t_s, log.rows[i - 1].t_s) << i;
    // Never more than one control period (plus a physics step) between rows.
    EXPECT_LE(log.rows[i].t_s - log.rows[i - 1].t_s, 1.0 / 30.0 + 0.005) << i;
  }
  const double span = log.rows.back().t_s - log.rows.front().t_s;
  EXPECT_NEAR(static_cast<double>(log.rows.size()), span * 30.0 + 1.0, 2.0);
  for (const auto& row : log.rows)
    for (const char* arm : {"left", "right"}) {
      ASSERT_TRUE(row.arms.count(arm)) << arm;
      const auto& a = row.arms.at(arm);
      ASSERT_TRUE(a.gripper_command && a.gripper_measured);
      EXPECT_GE(*a.gripper_measured, 0.0);
      EXPECT_LE(*a.gripper_measured, 1.0);
    }
}

void check_gripper_changes(const fs::path& dir, const DemoRecording& recording) {
  const json stages = read_json(dir / "stages.json");
  ASSERT_TRUE(stages.is_array());
  ASSERT_EQ(stages.size(), 8u);
  std::vector<double> gripper_times;
  double previous = -1.0;
  for (const auto& s : stages) {
    ASSERT_TRUE(s["t_s"].is_number() && s["tool"].is_string() && s["note"].is_string());
    EXPECT_GE(s["t_s"].get<double>(), previous);
    previous = s["t_s"].get<double>();
    EXPECT_FALSE(s["note"].get<std::string>().empty());
    if (s["tool"] == "set_gripper") gripper_times.push_back(s["t_s"].get<double>());
  }
  ASSERT_GE(gripper_times.size(), 2u);  // open and close around the first grasp
  const auto log = context::load_action_log(dir / "actions.jsonl");
  // Stage times are video times: video frame 0 is at video_start_s in the log's clock.
  const double video_start = recording.video_start_s;
  int changes = 0;
  std::set<double> explained;
  for (std::size_t i = 1; i < log.rows.size(); ++i)
    for (const char* arm : {"left", "right"}) {
      const double before = *log.rows[i - 1].arms.at(arm).gripper_command;
      const double after = *log.rows[i].arms.at(arm).gripper_command;
      if (before == after) continue;
      ++changes;
      // A set_gripper decision between the two rows (stage times are video times).
      bool found = false;
      for (double t : gripper_times)
        if (t + video_start > log.rows[i - 1].t_s - 1e-9 &&
            t + video_start <= log.rows[i].t_s + 1e-9) {
          found = true;
          explained.insert(t);
        }
      EXPECT_TRUE(found) << arm << " changed at " << log.rows[i].t_s;
    }
  EXPECT_GE(changes, 1);  // the close of the first grasp
  EXPECT_LE(explained.size(), gripper_times.size());
}

void check_manifest(const DemoRecording& recording) {
  const json m = recording_manifest(recording, json::array(), json(nullptr));
  EXPECT_EQ(m["task"], "arrange_t_shape");
  EXPECT_EQ(m["seed"], 1);
  EXPECT_EQ(m["fps"], 2.0);
  EXPECT_EQ(m["cameras"].size(), recording.cameras.size());
  EXPECT_EQ(m["video_start_s"], recording.frame_times_s.front());
  EXPECT_TRUE(m["outcome"] == "success" || m["outcome"] == "failure");
}

// One recording (about 20 s of work) for all the checks: ctest runs each test in a process.
TEST(DemoRecording, RecordsAShortEpisodeCheckedIndependently) {
  const fs::path dir = test::fresh_temp_dir("demo_recording");
  const auto c = short_config(dir);
  const DemoRecording recording = record_demonstration(validate_demo_recording(c), c);
  const auto videos = record::encode_videos(dir, c.video_fps);
  {
    SCOPED_TRACE("episode");
    check_episode(recording);
  }
  {
    SCOPED_TRACE("videos");
    check_videos(dir, recording, videos);
  }
  {
    SCOPED_TRACE("action_log");
    check_action_log(dir, recording);
  }
  {
    SCOPED_TRACE("gripper_changes");
    check_gripper_changes(dir, recording);
  }
  {
    SCOPED_TRACE("manifest");
    check_manifest(recording);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::agent
