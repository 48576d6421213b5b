#include "gptpolicy/motion/robot_profile.hpp"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::motion {
namespace {

namespace fs = std::filesystem;

fs::path temp_dir() {
  const auto d = fs::temp_directory_path() / ("gptpolicy_profile_" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

TEST(RobotProfile, YamCarriesThePaperTable) {
  const auto p = load_robot_profile("yam");
  EXPECT_EQ(p.name, "yam");
  EXPECT_EQ(p.model.dof(), 6);
  EXPECT_DOUBLE_EQ(p.motion.sampling.rate_hz, 100);
  EXPECT_DOUBLE_EQ(p.motion.sampling.translation_step_m, 0.005);
  EXPECT_DOUBLE_EQ(p.motion.sampling.rotation_step_rad, 0.035);
  EXPECT_DOUBLE_EQ(p.motion.sampling.linear_speed_mps, 0.08);
  EXPECT_DOUBLE_EQ(p.motion.sampling.angular_speed_radps, 0.5);
  EXPECT_TRUE(p.motion.joint_limits.velocity.isApprox(Eigen::VectorXd::Constant(6, 0.6)));
  EXPECT_TRUE(p.motion.joint_limits.acceleration.isApprox(Eigen::VectorXd::Constant(6, 2.0)));
  EXPECT_TRUE(p.motion.joint_limits.jerk.isApprox(Eigen::VectorXd::Constant(6, 12.0)));
  EXPECT_DOUBLE_EQ(p.motion.ik.numerical_tolerance_m, 1e-4);
  EXPECT_DOUBLE_EQ(p.motion.ik.numerical_tolerance_rad, 5e-4);
  EXPECT_DOUBLE_EQ(p.motion.ik.execution_tolerance_m, 0.002);
  EXPECT_DOUBLE_EQ(p.motion.ik.execution_tolerance_rad, 0.0174533);
  EXPECT_DOUBLE_EQ(p.motion.start_delay_s, 0.1);
  EXPECT_DOUBLE_EQ(p.motion.final_hold_s, 0.12);
  EXPECT_EQ(p.settling.method, "span");
  EXPECT_DOUBLE_EQ(p.settling.min_window_s, 0.3);
  EXPECT_DOUBLE_EQ(p.settling.timeout_s, 3.0);
  EXPECT_FALSE(p.tracking_guard_rad.has_value());
  ASSERT_EQ(p.arms.size(), 2u);
  EXPECT_EQ(p.arms[0].name, "left");
  EXPECT_GT(p.arms[0].base_in_world.position.y(), p.arms[1].base_in_world.position.y());
}

TEST(RobotProfile, ArxUsesAQuarterOfTheSdkVelocityAndATrackingGuard) {
  const auto p = load_robot_profile("arx_x5");
  EXPECT_TRUE(p.motion.joint_limits.velocity.isApprox(Eigen::VectorXd::Constant(6, 0.6)));
  EXPECT_EQ(p.settling.method, "speed");
  EXPECT_DOUBLE_EQ(*p.tracking_guard_rad, 0.12);
  EXPECT_DOUBLE_EQ(p.gripper_opening_m, 0.088);
}

TEST(RobotProfile, ExtendsOverridesOnlyWhatItNames) {
  const auto dir = temp_dir();
  std::ofstream(dir / "lab.json")
      << R"({"extends": "yam", "motion": {"tcp_linear_speed_mps": 0.05}, "settling": {"timeout_s": 5}})";
  const auto p = load_robot_profile((dir / "lab.json").string());
  EXPECT_DOUBLE_EQ(p.motion.sampling.linear_speed_mps, 0.05);
  EXPECT_DOUBLE_EQ(p.motion.sampling.angular_speed_radps, 0.5);
  EXPECT_DOUBLE_EQ(p.settling.timeout_s, 5.0);
  EXPECT_DOUBLE_EQ(p.settling.min_window_s, 0.3);
  std::ofstream(dir / "lab2.json") << R"({"extends": "lab.json", "name": "lab2"})";
  EXPECT_EQ(load_robot_profile((dir / "lab2.json").string()).name, "lab2");
  fs::remove_all(dir);
}

TEST(RobotProfile, ZeroNegativeOrMissingLimitsAreClearErrors) {
  const auto dir = temp_dir();
  for (const std::string bad :
       {R"({"extends": "yam", "motion": {"joint_jerk_limit_radps3": 0}})",
        R"({"extends": "yam", "motion": {"joint_velocity_limit_radps": -0.6}})",
        R"({"extends": "yam", "motion": {"tcp_linear_speed_mps": 0}})",
        R"({"extends": "yam", "motion": {"joint_acceleration_limit_radps2": [1, 2]}})",
        R"({"extends": "yam", "urdf": "robots/none.urdf"})",
        R"({"extends": "cycle.json"})", "not json"}) {
    std::ofstream(dir / "cycle.json") << bad;
    EXPECT_THROW(load_robot_profile((dir / "cycle.json").string()), std::runtime_error) << bad;
  }
  EXPECT_THROW(load_robot_profile("no_such_robot"), std::runtime_error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace gptpolicy::motion
