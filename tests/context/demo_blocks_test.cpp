// The demonstration as the model sees it: exact F2 (human, robot video) and F3a/F3b (video +
// action) text for the fixed demonstrations in tests/context/data, compared to golden files.
// Regenerate the goldens after an intended format change with
//   GPTPOLICY_UPDATE_GOLDEN=1 build/bin/test_context --gtest_filter='DemoBlocks*'
// and review the diff of tests/context/golden/.
#include "gptpolicy/context/demo_blocks.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "gptpolicy/context/action_encoding.hpp"
#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
const fs::path kData = fs::path(GPTPOLICY_SOURCE_DIR) / "tests/context/data";
const fs::path kGolden = fs::path(GPTPOLICY_SOURCE_DIR) / "tests/context/golden";

// Blocks as text: text blocks verbatim, image blocks as one descriptive line.
std::string render(const std::vector<Block>& blocks) {
  std::string out;
  for (const Block& b : blocks) {
    if (b.kind == Block::Kind::text) {
      out += b.text + "\n";
    } else {
      out += "<image " + b.label + " source=" + b.source + " camera=" + b.camera + " " +
             std::to_string(b.width) + "x" + std::to_string(b.height) + ">\n";
    }
    out += "\n";
  }
  return out;
}

void expect_golden(const std::string& name, const std::string& text) {
  const fs::path file = kGolden / name;
  if (const char* update = std::getenv("GPTPOLICY_UPDATE_GOLDEN"); update && *update) {
    std::ofstream(file, std::ios::binary) << text;
    return;
  }
  std::ifstream in(file, std::ios::binary);
  ASSERT_TRUE(in) << "missing golden " << file << " (GPTPOLICY_UPDATE_GOLDEN=1 writes it)";
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_EQ(text, ss.str()) << "golden " << name << " differs";
}

Demonstration aligned_robot_demo() {
  Demonstration d = load_demonstration(kData / "robot_demo");
  const ActionLog log = load_action_log(kData / "robot_demo/actions.jsonl");
  AlignmentOptions o;
  o.log_time_at_video_start = 100.0;
  o.video_fps = 24;
  align_actions(d, log, o);
  return d;
}

// The JSON record of a text block (the first '{' to the end), parsed.
json record_of(const Block& b) { return json::parse(b.text.substr(b.text.find('{'))); }

TEST(DemoBlocks, HumanVideoIsF2) {
  const auto blocks = human_video_blocks(load_demonstration(kData / "human_demo"));
  ASSERT_EQ(blocks.size(), 7u);
  EXPECT_EQ(blocks[0].text, "Historical human demonstration, t=0.000s");
  EXPECT_EQ(blocks[2].text, "Historical human demonstration, t=2.100s");
  EXPECT_EQ(blocks[4].text, "Historical human demonstration, t=5.867s");
  EXPECT_EQ(blocks[6].text,
            "End historical demonstration.\nUse the live scene for the current task.");
  for (const Block& b : blocks) EXPECT_TRUE(b.pinned);
  EXPECT_EQ(blocks[1].kind, Block::Kind::image);
  EXPECT_EQ(blocks[1].source, "demonstration");
  EXPECT_EQ(blocks[1].camera, "top");
  EXPECT_EQ(blocks[5].label, "image_2");
  // The PNG on disk is sent as a JPEG of the same size.
  const auto size = perception::jpeg_size(blocks[1].jpeg);
  EXPECT_EQ(size.width, 32);
  EXPECT_EQ(size.height, 24);
  EXPECT_EQ(blocks[1].width, 32);
  EXPECT_EQ(blocks[1].height, 24);
  expect_golden("f2_human.txt", render(blocks));
}

TEST(DemoBlocks, RobotVideoIsF2WithOneIdPerView) {
  const auto blocks = robot_demo_blocks(load_demonstration(kData / "robot_demo"), DemoMode::video);
  // Header, then per keyframe a record and two views, then the closing text.
  ASSERT_EQ(blocks.size(), 1u + 3 * 3 + 1);
  EXPECT_EQ(blocks[0].text.rfind("HISTORICAL DEMONSTRATION.\n", 0), 0u);
  EXPECT_EQ(blocks.back().text.rfind("END HISTORICAL DEMONSTRATION.\n", 0), 0u);
  const json r1 = record_of(blocks[4]);
  EXPECT_EQ(r1["t_s"], 2.5);
  EXPECT_EQ(r1["stage"], "left grasp");
  EXPECT_EQ(r1["image_ids"], (json{{"top", "image_2"}, {"left_wrist", "image_3"}}));
  EXPECT_EQ(blocks[5].label, "image_2");
  EXPECT_EQ(blocks[5].camera, "top");
  EXPECT_EQ(blocks[6].label, "image_3");
  EXPECT_EQ(blocks[6].camera, "left_wrist");
  for (const Block& b : blocks) {
    EXPECT_TRUE(b.pinned);
    if (b.kind == Block::Kind::image) {
      EXPECT_EQ(b.source, "demonstration");
    }
  }
  expect_golden("f2_robot_video.txt", render(blocks));
}

TEST(DemoBlocks, VideoPlusActionIsF3aAndF3b) {
  const auto blocks = robot_demo_blocks(aligned_robot_demo(), DemoMode::video_action);
  ASSERT_EQ(blocks.size(), 11u);
  const std::string& header = blocks[0].text;
  // The column header appears once per demonstration, in the header block.
  const std::string columns = "\"action_sample_encoding\": {";
  EXPECT_NE(header.find(columns), std::string::npos);
  std::size_t count = 0;
  for (const Block& b : blocks)
    for (auto at = b.text.find(columns); at != std::string::npos; at = b.text.find(columns, at + 1))
      ++count;
  EXPECT_EQ(count, 1u);
  const json r0 = record_of(blocks[1]);
  EXPECT_EQ(r0["state"]["recording_t_s"], 100);
  EXPECT_EQ(r0["state"]["left_eef_x_m"], 0.249);
  EXPECT_EQ(r0["state"]["left_gripper_measured"], 0.95);
  EXPECT_EQ(r0["state"]["left_state_from_top_capture_s"], -0.02);
  EXPECT_EQ(r0["state"]["right_gripper_measured"], 0.998765);
  EXPECT_EQ(r0["action"]["kind"], "recorded_bimanual_segment");
  EXPECT_EQ(r0["action"]["next_keyframe"], 1);
  EXPECT_EQ(r0["action"]["sample_period_s"], 1);
  // Segment 0 (t 0 .. 2.5 at 10 Hz): endpoints, 1 Hz, and both sides of the close at 1.5.
  std::vector<double> times;
  for (const auto& row : r0["action"]["sample_rows"]) times.push_back(row[2].get<double>());
  EXPECT_EQ(times, (std::vector<double>{0, 1, 1.4, 1.5, 2, 2.5}));
  EXPECT_TRUE(record_of(blocks[7])["action"].is_null());  // the last keyframe
  expect_golden("f3_robot_video_action.txt", render(blocks));
  // F3a: the first keyframe's record alone; F3b: the header's columns and the first segment.
  expect_golden("f3a_keyframe0.txt", blocks[1].text + "\n");
  const std::string& record = blocks[1].text;
  expect_golden("f3b_segment0.txt", header.substr(header.find("  \"action_sample_encoding\"")) +
                                        "\n" + record.substr(record.find("  \"action\": {")) +
                                        "\n");
}

// Every number the state and action of a demonstration hold, as the encodings would print them.
std::set<std::string> recorded_numbers(const Demonstration& d) {
  std::set<std::string> out;
  const auto add = [&](double v) {
    for (const int decimals : {3, 6}) {
      const std::string s = rounded_number(v, decimals).dump();
      if (s.size() >= 4) out.insert(s);  // short ones ("0", "1", "0.5") occur in any text
    }
  };
  const auto add_arm = [&](const ArmRecord& a) {
    for (const auto& v : {a.joint_measured_rad, a.joint_target_rad}) {
      if (v) {
        for (double x : *v) add(x);
      }
    }
    for (const auto& v : {a.eef_measured_xyz_xyzw, a.eef_target_xyz_xyzw}) {
      if (v) {
        for (double x : *v) add(x);
      }
    }
    for (const auto& v : {a.gripper_command, a.gripper_measured, a.command_from_top_capture_s,
                          a.state_from_top_capture_s})
      if (v) add(*v);
  };
  for (const auto& k : d.keyframes) {
    if (k.state) {
      if (k.state->recording_t_s) add(*k.state->recording_t_s);
      for (const auto& [n, a] : k.state->arms) add_arm(a);
    }
    if (k.action)
      for (const auto& s : k.action->samples) {
        if (s.recording_t_s) add(*s.recording_t_s);
        for (const auto& [n, a] : s.arms) add_arm(a);
      }
  }
  return out;
}

TEST(DemoBlocks, VideoModeStripsEveryStateAndActionNumber) {
  const Demonstration d = aligned_robot_demo();
  ASSERT_TRUE(d.has_actions());
  const auto numbers = recorded_numbers(d);
  ASSERT_GT(numbers.size(), 10u);
  const auto with_actions = robot_demo_blocks(d, DemoMode::video_action);
  const auto video = robot_demo_blocks(d, DemoMode::video);
  // The check can fail: the video + action text does contain them.
  std::string all_action;
  for (const Block& b : with_actions) all_action += b.text;
  int found = 0;
  for (const auto& n : numbers) found += all_action.find(n) != std::string::npos;
  EXPECT_GT(found, 5);
  const std::regex field(
      "state|recording_t_s|sample_rows|action|alignment|eef_|gripper_measured|joint_");
  for (const Block& b : video) {
    for (const auto& n : numbers)
      EXPECT_EQ(b.text.find(n), std::string::npos) << n << " in " << b.text;
    if (b.text.find('{') != std::string::npos && b.text.rfind("HISTORICAL", 0) != 0) {
      const json r = record_of(b);
      for (const auto& [key, value] : r.items()) EXPECT_FALSE(std::regex_search(key, field)) << key;
    }
  }
  // The same images in the same order in both modes.
  std::vector<std::string> a, v;
  for (const Block& b : with_actions) {
    if (b.kind == Block::Kind::image) a.push_back(b.label + b.camera);
  }
  for (const Block& b : video) {
    if (b.kind == Block::Kind::image) v.push_back(b.label + b.camera);
  }
  EXPECT_EQ(a, v);
  // Video mode's P2 text is the video one.
  EXPECT_NE(video[0].text.find("Input mode: Video."), std::string::npos);
  EXPECT_NE(with_actions[0].text.find("Input mode: Video + Action."), std::string::npos);
}

TEST(DemoBlocks, VideoPlusActionNeedsRecordedStateOrActions) {
  const Demonstration d = load_demonstration(kData / "robot_demo");
  ASSERT_FALSE(d.has_actions());
  EXPECT_THROW(robot_demo_blocks(d, DemoMode::video_action), DemoError);
  EXPECT_NO_THROW(robot_demo_blocks(d, DemoMode::video));
}

TEST(DemoBlocks, AMissingImageIsAnErrorNamingTheKeyframe) {
  Demonstration d = load_demonstration(kData / "robot_demo");
  d.keyframes[2].images["top"] = "frames/none.png";
  try {
    (void)robot_demo_blocks(d, DemoMode::video);
    FAIL();
  } catch (const DemoError& e) {
    EXPECT_EQ(e.field(), "keyframes[2].images.top");
  }
}

TEST(DemoBlocks, LargeImagesAreFittedTo1280Pixels) {
  const fs::path dir =
      fs::temp_directory_path() / ("gptpolicy_demo_big_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  perception::Image big;
  big.width = 2000;
  big.height = 1000;
  big.rgb.assign(static_cast<std::size_t>(big.width * big.height * 3), 120);
  {
    const auto jpeg = perception::encode_jpeg(big, 80);
    std::ofstream(dir / "big.jpg", std::ios::binary)
        .write(reinterpret_cast<const char*>(jpeg.data()),
               static_cast<std::streamsize>(jpeg.size()));
  }
  Demonstration d;
  d.source = "human";
  d.cameras = {"top"};
  d.dir = dir;
  Keyframe k;
  k.images["top"] = "big.jpg";
  d.keyframes.push_back(k);
  const auto blocks = human_video_blocks(d);
  ASSERT_EQ(blocks.size(), 3u);
  const auto size = perception::jpeg_size(blocks[1].jpeg);
  EXPECT_EQ(size.width, 1280);
  EXPECT_EQ(size.height, 640);
  EXPECT_EQ(blocks[1].width, 1280);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::context
