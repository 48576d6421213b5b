// Action logs (JSONL and CSV): loading untrusted files with errors naming file, line and column;
// saving; gripper and stop events; and the alignment of keyframes to the log with the sampling
// of each segment (paper, "State-Action Alignment and Sampling").
#include "gptpolicy/context/action_log.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "../support/temp_dir.hpp"
#include "gptpolicy/context/action_encoding.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
const fs::path kData = fs::path(GPTPOLICY_SOURCE_DIR) / "tests/context/data";

// The field of the error parsing text gives ("" when it loads).
std::string jsonl_error(const std::string& text) {
  try {
    (void)parse_action_log_jsonl(text, "log.jsonl");
  } catch (const DemoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("log.jsonl: ", 0), 0u) << e.what();
    return e.field();
  }
  return "";
}
std::string csv_error(const std::string& text) {
  try {
    (void)parse_action_log_csv(text, "log.csv");
  } catch (const DemoError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("log.csv: ", 0), 0u) << e.what();
    return e.field();
  }
  return "";
}

TEST(ActionLog, LoadsTheFixedLogAndWarnsOfTheDropOut) {
  const ActionLog log = load_action_log(kData / "robot_demo/actions.jsonl");
  ASSERT_EQ(log.rows.size(), 66u);
  EXPECT_DOUBLE_EQ(log.rows[15].t_s, 101.5);
  EXPECT_EQ(log.rows[15].arms.at("left").gripper_command, 0.0);
  EXPECT_EQ(log.rows[14].arms.at("left").gripper_command, 1.0);
  EXPECT_FALSE(log.rows[41].arms.at("right").gripper_measured);
  ASSERT_EQ(log.warnings.size(), 1u);
  // Rows at t = 4.0, 4.1, 4.2 are lines 41 to 43.
  EXPECT_NE(log.warnings[0].find("right.gripper_measured missing on lines 41-43"),
            std::string::npos)
      << log.warnings[0];
}

TEST(ActionLog, JsonlBadInputsNameLineAndColumn) {
  EXPECT_EQ(jsonl_error("{\"t_s\": 0}\n{\"t_s\": 0.1}\n"), "");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0}\n{\"t_s\": 0.2}\n{\"t_s\": 0.1}\n"), "line 3: t_s");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0}\n\n{\"t_s\": 0}\n"), "line 3: t_s");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0}\n{\"t_s\": 1.5}\n"), "line 2: t_s");  // gap over 1 s
  EXPECT_EQ(jsonl_error("{\"t_s\": 0}\n{\"t_s\": 1.0}\n"), "");             // gap of exactly 1 s
  EXPECT_EQ(jsonl_error("{\"t_s\": NaN}\n"), "line 1: column 9");
  EXPECT_EQ(jsonl_error("{\"t_s\": 1e999}\n"), "line 1: (row)");
  EXPECT_EQ(jsonl_error("{\"t_s\": \"0\"}\n"), "line 1: t_s");
  EXPECT_EQ(jsonl_error("{\"x\": 0}\n"), "line 1: x");
  EXPECT_EQ(jsonl_error("{}\n"), "line 1: t_s");
  EXPECT_EQ(jsonl_error("[1]\n"), "line 1: (row)");
  EXPECT_EQ(jsonl_error(""), "(file)");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": {\"eef_target_xyz_xyzw\": [1, 2, 3]}}\n"),
            "line 1: left.eef_target_xyz_xyzw");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": {\"gripper_command\": [1]}}\n"),
            "line 1: left.gripper_command");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": {\"joint_target_rad\": [1, 2]}}\n"
                        "{\"t_s\": 0.1, \"left\": {\"joint_target_rad\": [1, 2, 3]}}\n"),
            "line 2: left.joint_target_rad");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": {\"gripper_command\": 1}}\n"
                        "{\"t_s\": 0.1, \"left\": {\"gripper_command\": 1, \"oops\": 2}}\n"),
            "line 2: left.oops");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": {\"state_from_top_capture_s\": 1}}\n"),
            "line 1: left");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"control_sample_index\": -1}\n"),
            "line 1: control_sample_index");
  EXPECT_EQ(jsonl_error("{\"t_s\": 0, \"left\": null, \"right\": null}\r\n"), "");
}

TEST(ActionLog, JsonlErrorMessagesSayWhatIsWrong) {
  try {
    (void)parse_action_log_jsonl("{\"t_s\": 0}\n{\"t_s\": 0.2}\n{\"t_s\": 0.1}\n", "a.jsonl");
    FAIL();
  } catch (const DemoError& e) {
    EXPECT_NE(std::string(e.what()).find("goes back"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
  try {
    (void)parse_action_log_jsonl("{\"t_s\": 0}\n{\"t_s\": 0}\n", "a.jsonl");
    FAIL();
  } catch (const DemoError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicate"), std::string::npos) << e.what();
  }
}

const char* const kCsvHeader =
    "t_s,left_joint_target_rad_0,left_joint_target_rad_1,left_eef_target_x,left_eef_target_y,"
    "left_eef_target_z,left_eef_target_qx,left_eef_target_qy,left_eef_target_qz,"
    "left_eef_target_qw,left_gripper_command,right_gripper_measured\n";

TEST(ActionLog, CsvReadsChannelsAndEmptyCellsAsMissing) {
  const std::string text = std::string(kCsvHeader) +
                           "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n"
                           "0.1,,,0.3,0.1,0.2,0,1,0,0,null,\n";
  const ActionLog log = parse_action_log_csv(text, "log.csv");
  ASSERT_EQ(log.rows.size(), 2u);
  const ArmRecord& a = log.rows[0].arms.at("left");
  EXPECT_EQ(*a.joint_target_rad, (std::vector<double>{0.1, 0.2}));
  EXPECT_EQ((*a.eef_target_xyz_xyzw)[4], 1.0);
  EXPECT_EQ(a.gripper_command, 1.0);
  EXPECT_FALSE(a.joint_measured_rad);
  EXPECT_EQ(log.rows[0].arms.at("right").gripper_measured, 0.5);
  EXPECT_FALSE(log.rows[1].arms.at("left").joint_target_rad);
  EXPECT_FALSE(log.rows[1].arms.at("left").gripper_command);
  EXPECT_FALSE(log.rows[1].arms.count("right"));
  EXPECT_EQ(log.rows[1].control_sample_index, 1);
}

TEST(ActionLog, CsvBadInputsNameLineAndColumn) {
  const std::string h = kCsvHeader;
  const std::string good = "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n";
  EXPECT_EQ(csv_error(h + good), "");
  EXPECT_EQ(csv_error(h + good + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n"), "line 3: t_s");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1\n"), "line 2: (row)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5,7\n"), "line 2: (row)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,inf,0.5\n"),
            "line 2: left_gripper_command (column 11)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,nan,0.5\n"),
            "line 2: left_gripper_command (column 11)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1x,0.5\n"),
            "line 2: left_gripper_command (column 11)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1e999,0.5\n"),
            "line 2: left_gripper_command (column 11)");
  EXPECT_EQ(csv_error(h + ",0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n"), "line 2: t_s (column 1)");
  EXPECT_EQ(csv_error(h + "0.0,0.1,,0.3,0.1,0.2,0,1,0,0,1,0.5\n"), "line 2: left.joint_target_rad");
  EXPECT_EQ(csv_error(h + good + "2.5,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n"), "line 3: t_s");
  EXPECT_EQ(csv_error("t_s,left_wrist\n0\n"), "line 1: left_wrist (column 2)");
  EXPECT_EQ(csv_error("t_s,t_s\n0,0\n"), "line 1: t_s (column 2)");
  EXPECT_EQ(csv_error("left_gripper_command\n1\n"), "line 1: t_s");
  EXPECT_EQ(csv_error("t_s,left_eef_target_x\n0,1\n"), "line 1: left.eef_target_xyz_xyzw");
  EXPECT_EQ(csv_error("t_s,left_joint_target_rad_1\n0,1\n"), "line 1: left.joint_target_rad");
  EXPECT_EQ(csv_error("t_s\n"), "(file)");
  EXPECT_EQ(csv_error(""), "(file)");
}

TEST(ActionLog, FilesByExtensionAndTooLargeOnes) {
  const fs::path dir = test::fresh_temp_dir("action_log_files");
  fs::create_directories(dir);
  {
    std::ofstream(dir / "a.csv") << kCsvHeader << "0.0,0.1,0.2,0.3,0.1,0.2,0,1,0,0,1,0.5\n";
    std::ofstream(dir / "a.txt") << "{\"t_s\": 0}\n";
    std::ofstream(dir / "big.jsonl") << "{\"t_s\": 0}\n{\"t_s\": 0.5}\n";
  }
  EXPECT_EQ(load_action_log(dir / "a.csv").rows.size(), 1u);
  EXPECT_THROW(load_action_log(dir / "a.txt"), DemoError);
  EXPECT_THROW(load_action_log(dir / "missing.jsonl"), DemoError);
  EXPECT_EQ(load_action_log(dir / "big.jsonl", 24).rows.size(), 2u);  // exactly the limit
  try {
    (void)load_action_log(dir / "big.jsonl", 23);
    FAIL();
  } catch (const DemoError& e) {
    EXPECT_EQ(e.field(), "(file)");
    EXPECT_NE(std::string(e.what()).find("larger than 23 bytes"), std::string::npos);
  }
  fs::remove_all(dir);
}

TEST(ActionLog, SaveRoundTrips) {
  const ActionLog log = load_action_log(kData / "robot_demo/actions.jsonl");
  const fs::path dir = test::fresh_temp_dir("action_log_save");
  fs::create_directories(dir);
  save_action_log(log, dir / "out.jsonl");
  const ActionLog back = load_action_log(dir / "out.jsonl");
  ASSERT_EQ(back.rows.size(), log.rows.size());
  for (std::size_t i = 0; i < log.rows.size(); ++i) {
    EXPECT_EQ(back.rows[i].t_s, log.rows[i].t_s);
    EXPECT_EQ(back.rows[i].control_sample_index, log.rows[i].control_sample_index);
    for (const auto& [name, arm] : log.rows[i].arms)
      EXPECT_EQ(to_json(back.rows[i].arms.at(name)), to_json(arm)) << i << name;
  }
  EXPECT_EQ(back.warnings, std::vector<std::string>{std::string(back.warnings.at(0))});
  fs::remove_all(dir);
}

TEST(ActionEvents, GripperChangesAndTheStopOfTheFixedLog) {
  // The generator (tests/context/data/make_data.py) closes the left gripper at t = 1.5, opens it
  // at 5.5 and stops the left target at 5.0; recording time is video time + 100.
  const ActionLog log = load_action_log(kData / "robot_demo/actions.jsonl");
  const auto events = action_event_times(log);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_NEAR(events[0], 101.5, 1e-9);
  EXPECT_NEAR(events[1], 105.0, 1e-9);
  EXPECT_NEAR(events[2], 105.5, 1e-9);
}

ActionLogRow row_at(double t, double gripper_command = 1.0) {
  ActionLogRow r;
  r.t_s = t;
  r.arms["left"].gripper_command = gripper_command;
  r.arms["left"].gripper_measured = 0.9;
  r.arms["left"].eef_measured_xyz_xyzw = std::array<double, 7>{0.1, 0.2, 0.3, 0, 0, 0, 1};
  return r;
}

Demonstration two_keyframes(double t0, double t1) {
  Demonstration d;
  d.source = "robot";
  d.cameras = {"top"};
  for (const double t : {t0, t1}) {
    Keyframe k;
    k.t_s = t;
    k.images["top"] = "x.png";
    d.keyframes.push_back(k);
  }
  return d;
}

TEST(AlignActions, NearestStateWithinTheToleranceIsKeptBeyondItNull) {
  for (const double offset : {0.099, 0.101, -0.099, -0.101}) {
    ActionLog log;
    // Keyframe 0 is at video 0.2; its only nearby row is `offset` away.
    log.rows = {row_at(0.2 + offset), row_at(1.0), row_at(1.5)};
    Demonstration d = two_keyframes(0.2, 1.5);
    align_actions(d, log);
    const bool kept = std::abs(offset) < 0.1;
    ASSERT_EQ(d.keyframes[0].state.has_value(), kept) << offset;
    EXPECT_EQ(d.keyframes[0].alignment.value("matched", !kept), kept);
    EXPECT_NEAR(d.keyframes[0].alignment.value("offset_s", 9.0), offset, 1e-12);
    EXPECT_NEAR(d.keyframes[0].alignment.value("nearest_recording_t_s", 9.0), 0.2 + offset, 1e-12);
    if (kept) {
      EXPECT_NEAR(*d.keyframes[0].state->recording_t_s, 0.2 + offset, 1e-12);
      const ArmRecord& a = d.keyframes[0].state->arms.at("left");
      EXPECT_EQ(a.gripper_measured, 0.9);
      EXPECT_FALSE(a.gripper_command);     // state shows measured fields only
      EXPECT_FALSE(a.joint_measured_rad);  // missing stays missing
      EXPECT_NEAR(*a.state_from_top_capture_s, offset, 1e-12);
    }
  }
}

TEST(AlignActions, TheTopImageCaptureTimeAndTheVideoStartOffsetAreUsed) {
  ActionLog log;
  for (int i = 0; i <= 20; ++i) log.rows.push_back(row_at(50.0 + i * 0.1));
  Demonstration d = two_keyframes(0.5, 1.5);
  d.keyframes[0].image_times_s["top"] = 0.63;
  AlignmentOptions o;
  o.log_time_at_video_start = 50.0;
  align_actions(d, log, o);
  ASSERT_TRUE(d.keyframes[0].state);
  EXPECT_NEAR(*d.keyframes[0].state->recording_t_s, 50.6, 1e-9);
  EXPECT_NEAR(*d.keyframes[0].state->arms.at("left").state_from_top_capture_s, -0.03, 1e-9);
}

// Times of the samples kept in keyframe 0's segment.
std::vector<double> kept_times(const Demonstration& d) {
  std::vector<double> t;
  for (const auto& s : d.keyframes[0].action->samples) t.push_back(s.t_s);
  return t;
}

TEST(AlignActions, SegmentKeepsEndpointsOneHertzGripperChangesAndDropOuts) {
  ActionLog log;
  for (int i = 0; i <= 300; ++i) {
    const double t = i / 100.0;
    ActionLogRow r = row_at(t, i >= 124 ? 0.0 : 1.0);  // command closes between 1.23 and 1.24
    if (i >= 250 && i <= 251) r.arms["left"].gripper_measured.reset();  // a drop-out
    r.control_sample_index = 1000 + i;
    log.rows.push_back(r);
  }
  Demonstration d = two_keyframes(0.0, 3.0);
  AlignmentOptions o;
  o.video_fps = 10;
  align_actions(d, log, o);
  ASSERT_TRUE(d.keyframes[0].action);
  const ActionSegment& seg = *d.keyframes[0].action;
  EXPECT_EQ(seg.next_keyframe, 1);
  EXPECT_EQ(seg.samples_before_sampling, 301);
  const std::vector<double> expected = {0.0, 1.0, 1.23, 1.24, 2.0, 2.49, 2.50, 2.51, 2.52, 3.0};
  const auto got = kept_times(d);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], expected[i], 1e-9) << i;
  // Rows keep their index and their frame at 10 fps, with the offset to that frame's capture.
  EXPECT_EQ(seg.samples[2].control_sample_index, 1123);
  EXPECT_EQ(seg.samples[2].video_frame_index, 12);
  EXPECT_NEAR(*seg.samples[2].arms.at("left").command_from_top_capture_s, 0.03, 1e-9);
  EXPECT_EQ(seg.samples[2].arms.at("left").gripper_command, 1.0);
  EXPECT_EQ(seg.samples[3].arms.at("left").gripper_command, 0.0);
  // The last keyframe leads nowhere.
  EXPECT_FALSE(d.keyframes[1].action);
}

TEST(AlignActions, LongSegmentsKeepAboutOneSamplePerSecond) {
  ActionLog log;
  for (int i = 0; i <= 1000; ++i) log.rows.push_back(row_at(i * 0.01 + 0.003));
  Demonstration d = two_keyframes(0.0, 10.01);
  align_actions(d, log);
  const auto t = kept_times(d);
  EXPECT_EQ(d.keyframes[0].action->samples_before_sampling, 1001);
  ASSERT_EQ(t.size(), 11u);  // 0.003, then the first row at or after each whole second
  EXPECT_NEAR(t.front(), 0.003, 1e-9);
  EXPECT_NEAR(t.back(), 10.003, 1e-9);
  for (std::size_t i = 1; i < t.size(); ++i) {
    EXPECT_LE(t[i] - t[i - 1], 1.0 + 1e-9);
    EXPECT_GE(t[i] - t[i - 1], 0.99 - 1e-9);
  }
}

// Thinning for a token budget: the same rule at a coarser period, on the samples already kept.
TEST(ThinActionSamples, ACoarserPeriodKeepsEndpointsGripperChangesAndDropOuts) {
  ActionLog log;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 100.0;
    ActionLogRow r = row_at(t, i >= 524 ? 0.0 : 1.0);  // command closes between 5.23 and 5.24
    if (i >= 750 && i <= 751) r.arms["left"].gripper_measured.reset();  // a drop-out
    log.rows.push_back(r);
  }
  Demonstration d = two_keyframes(0.0, 10.0);
  align_actions(d, log);
  const std::size_t at_one_hertz = kept_times(d).size();
  const int dropped = thin_action_samples(d, 4.0);
  const std::vector<double> expected = {0.0, 4.0, 5.23, 5.24, 7.49, 7.50, 7.51, 7.52, 8.0, 10.0};
  const auto got = kept_times(d);
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], expected[i], 1e-9) << i;
  EXPECT_EQ(dropped, static_cast<int>(at_one_hertz - got.size()));
  EXPECT_EQ(d.keyframes[0].action->sample_period_s, 4.0);
  EXPECT_EQ(d.keyframes[0].action->samples_before_sampling, 1001);  // what was recorded
  // A period no coarser than the segment's own changes nothing.
  EXPECT_EQ(thin_action_samples(d, 2.0), 0);
  EXPECT_EQ(kept_times(d).size(), expected.size());
}

TEST(ThinActionSamples, FitDoublesThePeriodUntilTheRowsFitTheBudget) {
  ActionLog log;
  for (int i = 0; i <= 6000; ++i) log.rows.push_back(row_at(i / 100.0));
  Demonstration d = two_keyframes(0.0, 60.0);
  align_actions(d, log);
  const int at_one_hertz = estimate_action_row_tokens(d);
  // Recomputed from the encoded rows: bytes / 4.
  EXPECT_EQ(at_one_hertz,
            static_cast<int>((encode_action_rows(d.keyframes[0].action->samples).dump().size() + 3) / 4));
  const double period = fit_action_samples(d, at_one_hertz / 3);
  EXPECT_EQ(period, 4.0);  // 1 s -> 2 s (about half) -> 4 s (about a quarter)
  EXPECT_LE(estimate_action_row_tokens(d), at_one_hertz / 3);
  const auto t = kept_times(d);
  EXPECT_EQ(t.size(), 16u);  // 0, 4, ..., 60
  for (std::size_t i = 1; i < t.size(); ++i) EXPECT_NEAR(t[i] - t[i - 1], 4.0, 1e-9) << i;
  // A budget met already changes nothing; no actions at all gives period 0.
  Demonstration again = two_keyframes(0.0, 60.0);
  align_actions(again, log);
  EXPECT_EQ(fit_action_samples(again, at_one_hertz), 1.0);
  EXPECT_EQ(estimate_action_row_tokens(again), at_one_hertz);
  Demonstration none = two_keyframes(0.0, 1.0);
  EXPECT_EQ(fit_action_samples(none, 1), 0.0);
}

TEST(AlignActions, NoRowsMeansNoStateAndNoSegment) {
  ActionLog log;
  log.rows = {row_at(10.0)};
  Demonstration d = two_keyframes(0.0, 1.0);
  align_actions(d, log);
  EXPECT_FALSE(d.keyframes[0].state);
  EXPECT_FALSE(d.keyframes[0].action);
  EXPECT_FALSE(d.has_actions());
  EXPECT_FALSE(d.keyframes[0].alignment.value("matched", true));
}

TEST(AlignActions, FixedDemonstrationAlignsAndSavesAsAValidDemoJson) {
  Demonstration d = load_demonstration(kData / "robot_demo");
  const ActionLog log = load_action_log(kData / "robot_demo/actions.jsonl");
  AlignmentOptions o;
  o.log_time_at_video_start = 100.0;
  o.video_fps = 30;
  align_actions(d, log, o);
  ASSERT_TRUE(d.keyframes[1].state);
  EXPECT_NEAR(*d.keyframes[1].state->recording_t_s, 102.5, 1e-9);  // capture 102.52, row 102.5
  EXPECT_EQ(d.keyframes[1].state->arms.at("left").gripper_measured, 0.05);
  ASSERT_TRUE(d.keyframes[1].action);
  EXPECT_EQ(d.keyframes[1].action->samples_before_sampling, 36);  // 2.5 .. 6.0 at 10 Hz
  const fs::path dir = test::fresh_temp_dir("aligned_save");
  save_demonstration(d, dir);
  const Demonstration back = parse_demonstration(to_json(d).dump(), dir / "demo.json");
  EXPECT_EQ(to_json(back), to_json(d));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::context
