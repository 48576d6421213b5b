#include "gptpolicy/protocol/envelope.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/geometry/rpy.hpp"

namespace gptpolicy::protocol {
namespace {

Observation sample(int step) {
  Observation o;
  o.instruction = "arrange the blocks in a T";
  o.images = {{"left_wrist", "live_left_wrist", 640, 480, 1.0000004},
              {"top", "live_top", 640, 480, 1.0}};
  ArmState s;
  s.joint_pos = {0.1234567891, 1.047, 1.047, 0, 0, 0};
  s.joint_vel = std::vector<double>(6, 0.0);
  s.joint_torque = std::vector<double>(6, 0.5);
  s.tcp.position = {0.25, 0.0, 0.18};
  s.tcp.orientation = geometry::quaternion_from_rpy(M_PI, 0, 0);
  s.gripper_m = 0.095;
  s.gripper_normalized = 1.0;
  s.gripper_command_normalized = 1.0;
  o.arms = {{"left", s}, {"right", s}};
  o.env_step = step;
  return o;
}

TEST(Envelope, FirstStepOmitsPreviousResult) {
  const auto j = build_envelope(sample(0));
  EXPECT_FALSE(j.contains("previous_result"));
  EXPECT_EQ(j["instruction"], "arrange the blocks in a T");
  EXPECT_EQ(j["extra"]["env_step"], 0);
  EXPECT_EQ(j["extra"]["interface"], "cartesian_tcp");
  EXPECT_EQ(j["images"].size(), 2u);
  EXPECT_EQ(j["images"][0]["camera"], "left_wrist");
}

TEST(Envelope, LaterStepsCarryPreviousResult) {
  Observation o = sample(3);
  o.previous_result = nlohmann::json{{"tool", "move_to"}, {"status", "executed"}};
  const auto j = build_envelope(o);
  EXPECT_EQ(j["previous_result"]["status"], "executed");
  EXPECT_EQ(j["extra"]["env_step"], 3);
}

TEST(Envelope, StateHasEveryF1FieldRoundedToMicroUnits) {
  const auto j = build_envelope(sample(0));
  const auto& left = j["state"]["left"];
  for (const char* f : {"joint_pos", "joint_vel", "joint_torque", "tcp_pose_xyzrpy",
                        "tcp_pose_xyzquat", "gripper", "gripper_normalized",
                        "gripper_command_normalized", "gripper_vel", "gripper_torque",
                        "gravity_compensation"})
    EXPECT_TRUE(left.contains(f)) << f;
  EXPECT_DOUBLE_EQ(left["joint_pos"][0].get<double>(), 0.123457);
  EXPECT_EQ(left["tcp_pose_xyzquat"].size(), 7u);
  EXPECT_EQ(left["tcp_pose_xyzrpy"].size(), 6u);
  EXPECT_DOUBLE_EQ(std::abs(left["tcp_pose_xyzquat"][3].get<double>()), 1.0);
  EXPECT_DOUBLE_EQ(j["images"][0]["capture_s"].get<double>(), 1.0);
}

}  // namespace
}  // namespace gptpolicy::protocol
