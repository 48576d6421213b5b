#include "gptpolicy/robot/robot.hpp"

#include <cmath>

#include <gtest/gtest.h>

namespace gptpolicy::robot {
namespace {

Eigen::VectorXd vec(std::initializer_list<double> v) {
  Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
  Eigen::Index i = 0;
  for (double x : v) out[i++] = x;
  return out;
}

TEST(Fault, JsonHasCodeAndMessageAndTheArmOnlyWhenNamed) {
  const Fault whole{"invalid_command", "one opening per arm", ""};
  const auto j = whole.to_json();
  EXPECT_EQ(j["code"], "invalid_command");
  EXPECT_EQ(j["message"], "one opening per arm");
  EXPECT_FALSE(j.contains("arm"));
  const Fault one{"tracking_fault", "too far", "right"};
  EXPECT_EQ(one.to_json()["arm"], "right");
}

TEST(Fault, OnlyTheInterruptedCodeIsAnInterruption) {
  EXPECT_TRUE((Fault{"interrupted", "Ctrl+C", ""}).interrupted());
  for (const char* code : {"invalid_trajectory", "tracking_fault", "invalid_command",
                           "simulator_error", "simulator_warning", ""})
    EXPECT_FALSE((Fault{code, "", ""}).interrupted()) << code;
}

TEST(ArmExecution, JsonResidualsAndErrorsAreRecomputedFromRequestedAndMeasured) {
  ArmExecution e;
  e.arm = "left";
  e.moved = true;
  e.requested_joints = vec({0.1, 0.2, 0.3});
  e.submitted_joints = vec({0.1, 0.2, 0.29});
  e.measured_joints = vec({0.12, 0.17, 0.3});
  e.requested_tcp.position = {0.3, 0.0, 0.2};
  e.measured_tcp.position = {0.303, -0.004, 0.2};
  // Measured is turned 0.1 rad about z from requested.
  e.measured_tcp.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()));
  e.max_tracking_error_rad = 0.05;
  e.settle.settled = true;
  e.settle.method = motion::SettleMethod::span;
  const auto j = e.to_json();
  EXPECT_EQ(j["arm"], "left");
  EXPECT_TRUE(j["moved"].get<bool>());
  const auto residuals = j["joint_residuals"].get<std::vector<double>>();
  ASSERT_EQ(residuals.size(), 3u);
  EXPECT_NEAR(residuals[0], -0.02, 1e-12);
  EXPECT_NEAR(residuals[1], 0.03, 1e-12);
  EXPECT_NEAR(residuals[2], 0.0, 1e-12);
  EXPECT_EQ(j["submitted_joints"].get<std::vector<double>>(),
            (std::vector<double>{0.1, 0.2, 0.29}));
  const auto xyz = j["xyz_error_m"].get<std::vector<double>>();
  ASSERT_EQ(xyz.size(), 3u);
  EXPECT_NEAR(xyz[0], 0.003, 1e-12);
  EXPECT_NEAR(xyz[1], -0.004, 1e-12);
  EXPECT_NEAR(xyz[2], 0.0, 1e-12);
  EXPECT_NEAR(j["translation_error_m"].get<double>(), 0.005, 1e-12);  // a 3-4-5 triangle
  EXPECT_NEAR(j["rotation_error_rad"].get<double>(), 0.1, 1e-9);
  EXPECT_DOUBLE_EQ(j["max_tracking_error_rad"].get<double>(), 0.05);
  EXPECT_TRUE(j["settle"]["settled"].get<bool>());
  EXPECT_EQ(j["target_tcp_pose_xyzquat"].size(), 7u);
}

TEST(ExecutionReport, ArmsAreKeyedByName) {
  ExecutionReport r;
  r.started_s = 1.0;
  r.finished_s = 2.5;
  for (const char* name : {"left", "right"}) {
    ArmExecution e;
    e.arm = name;
    e.requested_joints = e.submitted_joints = e.measured_joints = vec({0.0});
    r.arms.push_back(e);
  }
  const auto j = r.to_json();
  EXPECT_DOUBLE_EQ(j["started_s"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(j["finished_s"].get<double>(), 2.5);
  ASSERT_TRUE(j["arms"].is_object());
  EXPECT_EQ(j["arms"].size(), 2u);
  EXPECT_EQ(j["arms"]["right"]["arm"], "right");
  EXPECT_EQ(j["arms"]["left"]["arm"], "left");
}

TEST(GripperReport, KeptCommandsAreNullAndArmsAreKeyedByName) {
  GripperReport r;
  GripperExecution kept;
  kept.arm = "left";
  kept.measured = 0.98;
  GripperExecution closed;
  closed.arm = "right";
  closed.requested = 0.0;
  closed.submitted = 0.35;
  closed.measured = 0.4;
  closed.residual = -0.4;
  closed.torque = 12.5;
  closed.contact = true;
  r.arms = {kept, closed};
  const auto j = r.to_json();
  EXPECT_TRUE(j["left"]["requested"].is_null());
  EXPECT_DOUBLE_EQ(j["right"]["requested"].get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j["right"]["submitted"].get<double>(), 0.35);
  EXPECT_DOUBLE_EQ(j["right"]["measured"].get<double>(), 0.4);
  EXPECT_DOUBLE_EQ(j["right"]["residual"].get<double>(), -0.4);
  EXPECT_DOUBLE_EQ(j["right"]["torque"].get<double>(), 12.5);
  EXPECT_TRUE(j["right"]["contact"].get<bool>());
  EXPECT_FALSE(j["left"]["contact"].get<bool>());
}

}  // namespace
}  // namespace gptpolicy::robot
