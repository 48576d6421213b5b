// demo.json: parsing and validation of untrusted files (errors name the field), loading with the
// images on disk, and an atomic save that loads back to the same demonstration.
#include "gptpolicy/context/demonstration.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/temp_dir.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const fs::path kData = fs::path(GPTPOLICY_SOURCE_DIR) / "tests/context/data";

json minimal() {
  return {{"schema_version", 1},
          {"source", "robot"},
          {"keyframes",
           {{{"t_s", 0.0}, {"images", {{"top", "a.png"}}}},
            {{"t_s", 1.5}, {"images", {{"top", "b.png"}}}}}}};
}

// The field a parse error names ("" when it parses).
std::string error_field(const json& j) {
  try {
    (void)parse_demonstration(j.dump(), "demo.json");
  } catch (const DemoError& e) {
    EXPECT_NE(std::string(e.what()).find("demo.json: " + e.field()), std::string::npos) << e.what();
    return e.field();
  }
  return "";
}

TEST(DemoMode, StringsRoundTripAndUnknownIsRefused) {
  EXPECT_STREQ(to_string(DemoMode::video), "video");
  EXPECT_STREQ(to_string(DemoMode::video_action), "video+action");
  EXPECT_EQ(demo_mode_from_string("video"), DemoMode::video);
  EXPECT_EQ(demo_mode_from_string("video+action"), DemoMode::video_action);
  EXPECT_THROW(demo_mode_from_string("video_action"), std::invalid_argument);
  EXPECT_THROW(demo_mode_from_string(""), std::invalid_argument);
}

TEST(ParseDemonstration, MinimalFileParsesWithCamerasDerivedTopFirst) {
  json j = minimal();
  j["keyframes"][1]["images"]["left_wrist"] = "c.png";
  const Demonstration d = parse_demonstration(j.dump(), "demo.json");
  EXPECT_EQ(d.source, "robot");
  ASSERT_EQ(d.keyframes.size(), 2u);
  EXPECT_DOUBLE_EQ(d.keyframes[1].t_s, 1.5);
  EXPECT_EQ(d.cameras, (std::vector<std::string>{"top", "left_wrist"}));
  EXPECT_FALSE(d.has_actions());
}

TEST(ParseDemonstration, ErrorsNameTheField) {
  const auto with = [](auto edit) {
    json j = minimal();
    edit(j);
    return error_field(j);
  };
  EXPECT_EQ(error_field(json::array()), "(top level)");
  EXPECT_EQ(with([](json& j) { j["schema_version"] = 2; }), "schema_version");
  EXPECT_EQ(with([](json& j) { j.erase("schema_version"); }), "schema_version");
  EXPECT_EQ(with([](json& j) { j["schema_version"] = "1"; }), "schema_version");
  EXPECT_EQ(with([](json& j) { j["source"] = "alien"; }), "source");
  EXPECT_EQ(with([](json& j) { j["source"] = nullptr; }), "source");
  EXPECT_EQ(with([](json& j) { j["title"] = 3; }), "title");
  EXPECT_EQ(with([](json& j) { j["bogus"] = 3; }), "bogus");
  // Found by fuzz_demo_json: an empty unknown key once gave an error with an empty field.
  EXPECT_EQ(with([](json& j) { j[""] = 3; }), "\"\"");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0][""] = 3; }), "keyframes[0].\"\"");
  EXPECT_EQ(with([](json& j) { j["keyframes"] = json::array(); }), "keyframes");
  EXPECT_EQ(with([](json& j) { j["keyframes"] = nullptr; }), "keyframes");
  EXPECT_EQ(with([](json& j) { j["keyframes"][1] = 5; }), "keyframes[1]");
  EXPECT_EQ(with([](json& j) { j["keyframes"][1]["t_s"] = 0.0; }), "keyframes[1].t_s");
  EXPECT_EQ(with([](json& j) { j["keyframes"][1]["t_s"] = -1.0; }), "keyframes[1].t_s");
  EXPECT_EQ(with([](json& j) { j["keyframes"][1]["t_s"] = "1"; }), "keyframes[1].t_s");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0].erase("t_s"); }), "keyframes[0].t_s");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0]["images"] = json::object(); }),
            "keyframes[0].images");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0]["images"]["top"] = "/etc/passwd"; }),
            "keyframes[0].images.top");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0]["images"]["top"] = "x/../../a.png"; }),
            "keyframes[0].images.top");
  EXPECT_EQ(with([](json& j) { j["keyframes"][0]["images"]["top"] = 7; }),
            "keyframes[0].images.top");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["image_times_s"] = {{"left_wrist", 0.1}};
            }),
            "keyframes[0].image_times_s.left_wrist");
  EXPECT_EQ(with([](json& j) { j["cameras"] = {"left_wrist"}; }), "keyframes[0].images.top");
  EXPECT_EQ(with([](json& j) { j["cameras"] = {"top", "top"}; }), "cameras[1]");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["state"] = {
                  {"arms", {{"left", {{"eef_measured_xyz_xyzw", {1, 2, 3, 0, 0, 0}}}}}}};
            }),
            "keyframes[0].state.arms.left.eef_measured_xyz_xyzw");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["state"] = {{"arms", {{"left", {{"gripper_measured", "1"}}}}}};
            }),
            "keyframes[0].state.arms.left.gripper_measured");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["action"] = {{"next_keyframe", 0}, {"samples", json::array()}};
            }),
            "keyframes[0].action.next_keyframe");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["action"] = {{"next_keyframe", 1},
                                             {"samples",
                                              {{{"control_sample_index", 0}, {"t_s", 0.0}},
                                               {{"control_sample_index", 1}, {"t_s", 0.0}}}}};
            }),
            "keyframes[0].action.samples[1].t_s");
  EXPECT_EQ(with([](json& j) {
              j["keyframes"][0]["action"] = {{"next_keyframe", 1},
                                             {"samples", {{{"control_sample_index", 0.5}}}}};
            }),
            "keyframes[0].action.samples[0].control_sample_index");
  EXPECT_EQ(with([](json&) {}), "");
}

TEST(ParseDemonstration, NonJsonAndNonFiniteNumbersAreRefused) {
  EXPECT_THROW(parse_demonstration("{", "demo.json"), DemoError);
  EXPECT_THROW(parse_demonstration("", "demo.json"), DemoError);
  std::string text = minimal().dump();
  text.replace(text.find("1.5"), 3, "1e999");
  EXPECT_THROW(parse_demonstration(text, "demo.json"), DemoError);
}

TEST(ParseDemonstration, KeyframeAndImageLimits) {
  json j = minimal();
  j["keyframes"] = json::array();
  for (int i = 0; i < kMaxKeyframes; ++i)
    j["keyframes"].push_back({{"t_s", i},
                              {"images",
                               {{"top", "t" + std::to_string(i) + ".png"},
                                {"left_wrist", "l" + std::to_string(i) + ".png"}}}});
  EXPECT_EQ(error_field(j), "");  // 24 keyframes, 48 images
  j["keyframes"][0]["images"]["right_wrist"] = "r.png";
  EXPECT_EQ(error_field(j), "keyframes");  // 49 distinct images
  j["keyframes"][0]["images"].erase("right_wrist");
  j["keyframes"].push_back({{"t_s", 99}, {"images", {{"top", "t0.png"}}}});
  EXPECT_EQ(error_field(j), "keyframes");  // 25 keyframes
  // The same file shown twice counts once.
  j["keyframes"].erase(24);
  j["keyframes"][1]["images"]["right_wrist"] = "./t0.png";
  EXPECT_EQ(error_field(j), "");
}

Demonstration full_demo() {
  Demonstration d;
  d.title = "t";
  d.source = "robot";
  d.summary = "s";
  d.source_robot = "yam";
  d.cameras = {"top", "left_wrist"};
  for (int i = 0; i < 2; ++i) {
    Keyframe k;
    k.t_s = 0.25 + i * 1.1;
    k.stage = "stage " + std::to_string(i);
    k.roles = {{"left", "holds"}, {"right", "waits"}};
    k.images = {{"top", "a" + std::to_string(i) + ".png"}, {"left_wrist", "b.png"}};
    k.image_times_s = {{"top", k.t_s + 0.01}};
    KeyframeState s;
    s.recording_t_s = 10.123456789;
    ArmRecord arm;
    arm.eef_measured_xyz_xyzw = std::array<double, 7>{0.1, 0.2, 0.3, 0, 0, 0, 1};
    arm.gripper_measured = 0.5;
    arm.joint_measured_rad = std::vector<double>{0.1, 0.2};
    s.arms["left"] = arm;
    k.state = s;
    k.alignment = {{"matched", true}};
    if (i == 0) {
      ActionSegment seg;
      seg.next_keyframe = 1;
      ActionSample a;
      a.control_sample_index = 7;
      a.video_frame_index = 3;
      a.t_s = 0.3;
      a.arms["right"].gripper_command = 1.0 / 3.0;
      seg.samples.push_back(a);
      seg.samples_before_sampling = 12;
      k.action = seg;
    }
    d.keyframes.push_back(k);
  }
  return d;
}

void expect_equal(const Demonstration& a, const Demonstration& b) {
  EXPECT_EQ(to_json(a), to_json(b));
}

TEST(SaveDemonstration, RoundTripsThroughParseAndLeavesNoTemporaryFile) {
  const fs::path dir = test::fresh_temp_dir("demo_save");
  const Demonstration d = full_demo();
  save_demonstration(d, dir);
  std::ifstream in(dir / "demo.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const Demonstration back = parse_demonstration(text, dir / "demo.json");
  expect_equal(d, back);
  // Independent spot checks of values the writer had to keep exactly.
  EXPECT_EQ(back.keyframes[0].state->recording_t_s, 10.123456789);
  EXPECT_EQ(back.keyframes[0].action->samples[0].arms.at("right").gripper_command, 1.0 / 3.0);
  EXPECT_EQ(back.keyframes[0].action->samples_before_sampling, 12);
  EXPECT_FALSE(back.keyframes[0].action->samples[0].arms.at("right").gripper_measured);
  EXPECT_TRUE(back.has_actions());
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir)) ++files;
  EXPECT_EQ(files, 1);
  fs::remove_all(dir);
}

TEST(SaveDemonstration, AnInvalidDemonstrationIsNotWritten) {
  const fs::path dir = test::fresh_temp_dir("demo_save_bad");
  fs::create_directories(dir);
  { std::ofstream(dir / "demo.json") << "previous"; }
  Demonstration d = full_demo();
  d.keyframes[1].t_s = d.keyframes[0].t_s;  // not increasing
  EXPECT_THROW(save_demonstration(d, dir), DemoError);
  std::ifstream in(dir / "demo.json");
  std::string kept;
  in >> kept;
  EXPECT_EQ(kept, "previous");
  fs::remove_all(dir);
}

TEST(LoadDemonstration, LoadsTheFixedDemonstrationsWithTheirImages) {
  const Demonstration robot = load_demonstration(kData / "robot_demo");
  EXPECT_EQ(robot.keyframes.size(), 3u);
  EXPECT_EQ(robot.dir, kData / "robot_demo");
  EXPECT_EQ(robot.cameras, (std::vector<std::string>{"top", "left_wrist"}));
  const Demonstration human = load_demonstration(kData / "human_demo" / "demo.json");
  EXPECT_EQ(human.source, "human");
  EXPECT_EQ(human.keyframes.size(), 3u);
}

class LoadImages : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::fresh_temp_dir("demo_load");
    fs::create_directories(dir_);
    perception::Image img;
    img.width = 8;
    img.height = 6;
    img.rgb.assign(8 * 6 * 3, 90);
    perception::write_png(img, dir_ / "a.png");
    perception::write_png(img, dir_ / "b.png");
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string load_field(const json& j) {
    std::ofstream(dir_ / "demo.json") << j.dump();
    try {
      (void)load_demonstration(dir_);
    } catch (const DemoError& e) {
      return e.field();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(LoadImages, MissingCorruptAndEscapingImagesNameTheField) {
  EXPECT_EQ(load_field(minimal()), "");
  { std::ofstream(dir_ / "b.png") << "not an image"; }
  EXPECT_EQ(load_field(minimal()), "keyframes[1].images.top");
  fs::remove(dir_ / "b.png");
  EXPECT_EQ(load_field(minimal()), "keyframes[1].images.top");
  // A link that leads out of the directory is refused even though the name is relative.
  const fs::path outside = dir_.parent_path() / ("outside_" + dir_.filename().string() + ".png");
  fs::copy_file(dir_ / "a.png", outside, fs::copy_options::overwrite_existing);
  fs::create_symlink(outside, dir_ / "b.png");
  EXPECT_EQ(load_field(minimal()), "keyframes[1].images.top");
  fs::remove(outside);
}

TEST_F(LoadImages, MissingAndOversizedFilesAreErrors) {
  EXPECT_THROW(load_demonstration(dir_ / "nope.json"), DemoError);
  {
    std::ofstream big(dir_ / "demo.json");
    big << std::string(kMaxDemoJsonBytes + 10, ' ');
  }
  try {
    (void)load_demonstration(dir_);
    FAIL();
  } catch (const DemoError& e) {
    EXPECT_NE(std::string(e.what()).find("MiB"), std::string::npos);
  }
}

}  // namespace
}  // namespace gptpolicy::context
