// The tool calls scripted oracles send, as a model's reply text: one arm moves or sets its
// gripper, the others are null. Shared by every task's oracle so they speak the same protocol.
#pragma once

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace gptpolicy::sim {

//! Tool down (tool +z along base -z), turned about the vertical by yaw: quaternion x, y, z, w.
std::array<double, 4> tool_down_quat(double yaw);

//! move_to for one pose, move_eef_chunk for several; each pose is x, y, z in the arm's base
//! frame and the yaw of a tool-down orientation (w); arms other than `arm` are null.
std::string single_arm_move_call(const std::vector<std::string>& arm_names, int arm,
                                 const std::vector<Eigen::Vector4d>& poses,
                                 const std::string& note);

//! set_gripper for one arm (opening normalized, 1 open); the others null.
std::string single_arm_gripper_call(const std::vector<std::string>& arm_names, int arm,
                                    double opening, const std::string& note);

}  // namespace gptpolicy::sim
