// F3b's row encoding: the column header, rows in column order, "=" for a repeated joint, pose or
// gripper value, null for a missing one, rounding (3 decimals for motion, 6 otherwise), and a
// decoder that gives back the rounded input.
#include "gptpolicy/context/action_encoding.hpp"

#include <gtest/gtest.h>

#include <random>

namespace gptpolicy::context {
namespace {

using json = nlohmann::json;

TEST(ActionEncoding, ColumnsAreF3bsHeader) {
  const std::string expected =
      R"([["control_sample_index"],["video_frame_index"],["t_s"],["recording_t_s"],)"
      R"(["left","joint_target_rad"],["left","eef_target_xyz_xyzw"],["left","gripper_command"],)"
      R"(["left","gripper_measured"],["left","command_from_top_capture_s"],)"
      R"(["left","state_from_top_capture_s"],["right","joint_target_rad"],)"
      R"(["right","eef_target_xyz_xyzw"],["right","gripper_command"],)"
      R"(["right","gripper_measured"],["right","command_from_top_capture_s"],)"
      R"(["right","state_from_top_capture_s"]])";
  EXPECT_EQ(action_sample_columns().dump(), expected);
}

TEST(ActionEncoding, RoundedNumbersPrintWithoutTrailingZerosOrNegativeZero) {
  EXPECT_EQ(rounded_number(1.0, 6).dump(), "1");
  EXPECT_EQ(rounded_number(0.0504, 3).dump(), "0.05");
  EXPECT_EQ(rounded_number(0.0503349, 6).dump(), "0.050335");
  EXPECT_EQ(rounded_number(-0.0001, 3).dump(), "0");
  EXPECT_EQ(rounded_number(1.0296384, 6).dump(), "1.029638");
  EXPECT_EQ(rounded_number(-0.5294, 3).dump(), "-0.529");
  EXPECT_EQ(rounded_number(123456.0000004, 6).dump(), "123456");
  // Huge values stay finite numbers (rounding them must not overflow to inf, printed "null").
  EXPECT_EQ(rounded_number(1e300, 6).dump(), "1e+300");
  EXPECT_EQ(rounded_number(-2.5e17, 3).dump(), "-2.5e+17");
}

ActionSample sample(long index, double t) {
  ActionSample s;
  s.control_sample_index = index;
  s.video_frame_index = index / 2;
  s.t_s = t;
  s.recording_t_s = t + 0.0123456789;
  ArmRecord left;
  left.joint_target_rad = std::vector<double>{0.10312, -0.0031, 0.011};
  left.eef_target_xyz_xyzw =
      std::array<double, 7>{0.2121, -0.024, 0.057, 0.08, 0.854, -0.065, 0.509};
  left.gripper_command = 1.0;
  left.gripper_measured = 0.99912345;
  left.command_from_top_capture_s = 0.0503349;
  left.state_from_top_capture_s = 0.057664;
  left.joint_measured_rad = std::vector<double>{9, 9, 9};  // measured joints are not a column
  s.arms["left"] = left;
  return s;
}

TEST(ActionEncoding, RepeatsBecomeEqualsSignsAndTimesStayExplicit) {
  std::vector<ActionSample> samples = {sample(0, 0.029), sample(30, 1.0296384)};
  // Second row: the left targets and gripper repeat after rounding; the right arm appears.
  samples[1].arms["left"].joint_target_rad = std::vector<double>{0.10349, -0.0031, 0.011};
  samples[1].arms["left"].command_from_top_capture_s = 0.0503349;  // a time: never "="
  samples[1].arms["right"].gripper_command = 0.5;
  const json rows = encode_action_rows(samples);
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(
      rows[0].dump(),
      R"([0,0,0.029,0.041346,[0.103,-0.003,0.011],[0.212,-0.024,0.057,0.08,0.854,-0.065,0.509],)"
      R"(1,0.999123,0.050335,0.057664,null,null,null,null,null,null])");
  EXPECT_EQ(rows[1].dump(), R"([30,15,1.029638,1.041984,"=","=","=","=",0.050335,0.057664,)"
                            R"(null,null,0.5,null,null,null])");
}

TEST(ActionEncoding, AMissingValueIsNullNeverEqualsAndAValueAfterItIsExplicit) {
  std::vector<ActionSample> samples = {sample(0, 0), sample(1, 1), sample(2, 2)};
  samples[1].arms["left"].gripper_measured.reset();
  const json rows = encode_action_rows(samples);
  EXPECT_TRUE(rows[1][7].is_null());
  EXPECT_EQ(rows[2][7], 0.999123);
  EXPECT_EQ(rows[2][6], "=");
}

TEST(ActionEncoding, DecodeInvertsEncodeUpToRounding) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  std::bernoulli_distribution missing(0.2), repeat(0.5);
  std::vector<ActionSample> samples;
  for (int i = 0; i < 200; ++i) {
    ActionSample s;
    s.control_sample_index = i * 3;
    if (!missing(rng)) s.video_frame_index = i;
    s.t_s = i * 0.37 + u(rng) * 1e-4;
    if (!missing(rng)) s.recording_t_s = 1000 + s.t_s;
    for (const char* arm : {"left", "right"}) {
      if (missing(rng)) continue;
      ArmRecord a;
      const ArmRecord* prev = samples.empty() || !samples.back().arms.count(arm)
                                  ? nullptr
                                  : &samples.back().arms.at(arm);
      if (prev && repeat(rng)) a = *prev;  // exercise "="
      if (!missing(rng) && !(prev && repeat(rng)))
        a.joint_target_rad = std::vector<double>{u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
      if (!missing(rng) && !(prev && repeat(rng)))
        a.eef_target_xyz_xyzw =
            std::array<double, 7>{u(rng), u(rng), u(rng), u(rng), u(rng), u(rng), u(rng)};
      if (missing(rng))
        a.gripper_command.reset();
      else if (!(prev && repeat(rng)))
        a.gripper_command = u(rng);
      if (missing(rng))
        a.gripper_measured.reset();
      else if (!(prev && repeat(rng)))
        a.gripper_measured = u(rng);
      if (!missing(rng)) a.command_from_top_capture_s = u(rng) * 0.05;
      if (!missing(rng)) a.state_from_top_capture_s = u(rng) * 0.05;
      s.arms[arm] = a;
    }
    samples.push_back(s);
  }
  const json rows = encode_action_rows(samples);
  int equals = 0;
  for (const auto& row : rows)
    for (const auto& cell : row) equals += cell == "=";
  EXPECT_GT(equals, 50);
  // Through text, as the model receives it.
  const auto decoded = decode_action_rows(json::parse(rows.dump()));
  ASSERT_EQ(decoded.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const ActionSample want = encoded_part(samples[i]);
    EXPECT_EQ(decoded[i].control_sample_index, want.control_sample_index);
    EXPECT_EQ(decoded[i].video_frame_index, want.video_frame_index);
    EXPECT_EQ(decoded[i].t_s, want.t_s);
    EXPECT_EQ(decoded[i].recording_t_s, want.recording_t_s);
    ASSERT_EQ(decoded[i].arms.size(), want.arms.size()) << i;
    for (const auto& [name, arm] : want.arms)
      EXPECT_EQ(to_json(decoded[i].arms.at(name)), to_json(arm)) << i << " " << name;
  }
}

TEST(ActionEncoding, RoundingIsToThreeAndSixDecimals) {
  const ActionSample s = encoded_part(sample(0, 0.1234567));
  EXPECT_EQ(s.t_s, 0.123457);
  EXPECT_EQ((*s.arms.at("left").joint_target_rad)[0], 0.103);
  EXPECT_EQ((*s.arms.at("left").eef_target_xyz_xyzw)[0], 0.212);
  EXPECT_EQ(*s.arms.at("left").gripper_measured, 0.999123);
  EXPECT_FALSE(s.arms.at("left").joint_measured_rad);
}

TEST(ActionEncoding, MalformedRowsAreRefused) {
  const json good = encode_action_rows({sample(0, 0), sample(1, 1)});
  EXPECT_NO_THROW(decode_action_rows(good));
  const auto refused = [&](auto edit) {
    json rows = good;
    edit(rows);
    EXPECT_THROW(decode_action_rows(rows), EncodingError) << rows.dump();
  };
  refused([](json& r) { r = json::object(); });
  refused([](json& r) { r[0] = 5; });
  refused([](json& r) { r[0].erase(3); });
  refused([](json& r) { r[0][4] = "="; });                  // "=" in the first row
  refused([](json& r) { r[1][8] = "="; });                  // "=" in a time column
  refused([](json& r) { r[0][5] = json::array({1, 2}); });  // pose of two values
  refused([](json& r) { r[0][0] = 0.5; });
  refused([](json& r) { r[0][0] = nullptr; });
  refused([](json& r) { r[0][2] = "0.1"; });
  refused([](json& r) { r[0][6] = json::array(); });
  refused([](json& r) {
    r[0][10] = nullptr;
    r[1][10] = "=";
  });
}

}  // namespace
}  // namespace gptpolicy::context
