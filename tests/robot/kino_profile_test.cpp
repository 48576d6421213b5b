// The Morphi Kino profile (issue 14): the paper's configuration table, the mobile body read
// from the URDF, and clear errors for a broken body section.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/geometry/so3.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::robot {
namespace {

namespace fs = std::filesystem;

TEST(KinoProfile, CarriesThePaperTable) {
  const auto p = load_robot_profile("kino");
  EXPECT_EQ(p.name, "kino");
  EXPECT_EQ(p.model.dof(), 7);
  const auto& s = p.motion.sampling;
  EXPECT_DOUBLE_EQ(s.rate_hz, 10);
  EXPECT_TRUE(s.per_axis_rot6d);
  EXPECT_DOUBLE_EQ(s.translation_step_m, 0.003);
  EXPECT_DOUBLE_EQ(s.rotation_step_rot6d, 0.02);
  EXPECT_DOUBLE_EQ(s.linear_speed_mps, 0.03);  // per axis, implied by 0.003 m at 10 Hz
  // min(0.2, URDF velocity) per joint; the URDF says 1.5 rad/s.
  for (int i = 0; i < 7; ++i) {
    EXPECT_DOUBLE_EQ(p.motion.joint_limits.velocity[i],
                     std::min(0.2, p.model.limits().velocity[i]));
    EXPECT_FALSE(std::isfinite(p.motion.joint_limits.acceleration[i]));  // N/A in the paper
    EXPECT_FALSE(std::isfinite(p.motion.joint_limits.jerk[i]));
  }
  EXPECT_DOUBLE_EQ(p.motion.ik.execution_tolerance_m, 0.003);
  EXPECT_DOUBLE_EQ(p.motion.ik.execution_tolerance_rad, 0.02);
  EXPECT_DOUBLE_EQ(p.motion.max_joint_step_rad, 0.15);
  EXPECT_DOUBLE_EQ(p.motion.final_hold_s, 1.0);
  EXPECT_DOUBLE_EQ(p.motion.max_reference_duration_s, 30);
  EXPECT_DOUBLE_EQ(p.motion.max_playback_s, 30);
  EXPECT_EQ(p.settling.method, motion::SettleMethod::final_hold);
  EXPECT_DOUBLE_EQ(p.settling.position_tolerance_rad, 0.015);
  EXPECT_EQ(p.settling.min_samples, 10);
  EXPECT_DOUBLE_EQ(p.settling.max_span_rad, 0.005);
  EXPECT_DOUBLE_EQ(p.settling.timeout_s, 1.0);
  ASSERT_TRUE(p.tracking_guard_rad);
  EXPECT_DOUBLE_EQ(*p.tracking_guard_rad, 0.08);
  EXPECT_TRUE(p.one_arm_per_call);
  EXPECT_EQ(p.cameras, (std::vector<std::string>{"head", "chest", "left_wrist", "right_wrist"}));
  EXPECT_EQ(p.image_width, 1280);
  EXPECT_EQ(p.image_height, 720);
  EXPECT_EQ(p.scene, "room");
  EXPECT_EQ(p.tools, (std::vector<std::string>{"move_base", "turn_head", "move_waist"}));
}

TEST(KinoProfile, BodyJointsAndMountsComeFromTheUrdf) {
  const auto p = load_robot_profile("kino");
  ASSERT_TRUE(p.body);
  const auto& b = *p.body;
  std::vector<std::string> names;
  for (const auto& j : b.joints) names.push_back(j.name);
  EXPECT_EQ(names, (std::vector<std::string>{"base_x", "base_y", "base_yaw", "waist", "head_pan",
                                             "head_tilt"}));
  EXPECT_TRUE(b.joints[2].continuous);
  EXPECT_DOUBLE_EQ(b.joints[3].lower, -0.1);
  EXPECT_DOUBLE_EQ(b.joints[3].upper, 0.6);
  EXPECT_DOUBLE_EQ(b.joints[5].home, 0.45);
  // The mounts at home: the shoulders at (0.03, +-0.22) and 0.42 + 0.68 m up (the docs' table),
  // level; the chains follow the body.
  Eigen::VectorXd q = b.home();
  for (size_t a = 0; a < 2; ++a) {
    const auto m = b.mount(a, q);
    EXPECT_LT((m.position - Eigen::Vector3d(0.03, a == 0 ? 0.22 : -0.22, 1.10)).norm(), 1e-12);
    EXPECT_LT(geometry::angle_between(m.orientation, Eigen::Quaterniond::Identity()), 1e-12);
  }
  q[0] = 1.0, q[1] = -0.5, q[2] = M_PI / 2;  // drive and turn left
  const auto moved = b.mount(0, q);
  // The left shoulder (0.03, 0.22) in the base turned by 90 degrees: (1 - 0.22, -0.5 + 0.03).
  EXPECT_NEAR(moved.position.x(), 1.0 - 0.22, 1e-9);
  EXPECT_NEAR(moved.position.y(), -0.5 + 0.03, 1e-9);
  q[3] = 0.3;  // the waist leans the shoulders forward and down
  EXPECT_LT(b.mount(0, q).position.z(), moved.position.z());
  // The torso and head guard the arms in the safety layer, attached to the body.
  int attached = 0;
  for (const auto& o : p.safety.obstacles) attached += o.attached.has_value();
  EXPECT_EQ(attached, 2);
}

std::string load_error(const std::string& text) {
  const auto dir = fs::temp_directory_path() / ("gptpolicy_kino_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "broken.json") << text;
  std::string message;
  try {
    load_robot_profile((dir / "broken.json").string());
  } catch (const std::exception& e) {
    message = e.what();
  }
  fs::remove_all(dir);
  return message;
}

TEST(KinoProfile, BrokenBodySectionsNameTheField) {
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"speeds": {"waist": null}}})")
                .find("body.speeds.waist"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"home": {"waist": 2.0}}})")
                .find("body.home.waist"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"attach_link": "no_link"}})")
                .find("has no chain from \"world\" to \"no_link\""),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "arms": {"left": {"base_link": "nowhere"}}})")
                .find("to \"nowhere\""),
            std::string::npos);
  // Arms must hang from the attach link with no joint between (else their mount is not fixed).
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"attach_link": "base_link"}})")
                .find("arms.left.base_link"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"home": {"head_tlt": 0.2}}})")
                .find("body.home.head_tlt"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "motion": {"joint_velocity_limit_radps": 0.3}})")
                .find("cannot both be given"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"self_obstacles": [{"name": "table", "shape": "sphere", "pose_xyzquat": [0,0,1,0,0,0,1], "radius_m": 0.1}]}})")
                .find("already an obstacle"),
            std::string::npos);
  // A fixed rig cannot offer the body tools, nor drop its acceleration limits.
  EXPECT_NE(load_error(R"({"extends": "yam", "tools": ["move_base"]})").find("needs a \"body\""),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "yam", "motion": {"joint_jerk_limit_radps3": null}})")
                .find("motion.joint_jerk_limit_radps3"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "motion": {"sampling_metric": "manhattan"}})")
                .find("motion.sampling_metric"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "settling": {"method": "hope"}})")
                .find("final_hold"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "body": {"self_obstacles": [{"name": "x", "shape": "cone", "pose_xyzquat": [0,0,0,0,0,0,1]}]}})")
                .find("self_obstacles[0].shape"),
            std::string::npos);
  EXPECT_NE(load_error(R"({"extends": "kino", "cameras": {"width": 100000}})").find("cameras"),
            std::string::npos);
}

}  // namespace
}  // namespace gptpolicy::robot
