// The tool calls scripted oracles send, as a model's reply text: one arm moves or sets its
// gripper, the others are null. Shared by every task's oracle so they speak the same protocol.
#pragma once

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::sim {

class SimRobot;

//! Tool down (tool +z along base -z), turned about the vertical by yaw: quaternion x, y, z, w.
std::array<double, 4> tool_down_quat(double yaw);

//! move_to for one pose, move_eef_chunk for several; each pose is x, y, z in the arm's base
//! frame and the yaw of a tool-down orientation (w); arms other than `arm` are null.
std::string single_arm_move_call(const std::vector<std::string>& arm_names, int arm,
                                 const std::vector<Eigen::Vector4d>& poses,
                                 const std::string& note);

//! The same with whole poses (position and orientation in the arm's base frame): for arms whose
//! base frame is not level (a leaning waist), where a tool-down yaw does not say it.
std::string single_arm_pose_call(const std::vector<std::string>& arm_names, int arm,
                                 const std::vector<geometry::Pose>& poses,
                                 const std::string& note);

//! set_gripper for one arm (opening normalized, 1 open); the others null.
std::string single_arm_gripper_call(const std::vector<std::string>& arm_names, int arm,
                                    double opening, const std::string& note);

//! locate_point on the top camera (pixel [8, 8], inside any image size): a decision that moves
//! nothing, so an interactive episode's think time passes while the oracle waits (for its turn, for
//! a cue).
std::string wait_call(const std::string& note);

//! done with its summary and hindsight, as a model ends an episode.
std::string done_call(const std::string& summary, const std::string& hindsight);

//! give_up with its reason (and a hindsight when not empty).
std::string give_up_call(const std::string& reason, const std::string& hindsight = "");

//! How far an arm's finger pads reach past its TCP along the tool axis (m), from the model's
//! geometry in the current scene; 0.02 (a 4 cm pad centred on the TCP) when the model names
//! neither `<arm>_pad_a` nor `<arm>_tcp`. Oracles keep the pads off the table with it.
double pad_reach_below_tcp(const SimRobot& robot, const std::string& arm);

//! An oracle's numeric parameter from its task file's "oracle" object (untrusted): the finite
//! number at key, else fallback.
double oracle_param(const nlohmann::json& params, const char* key, double fallback);

}  // namespace gptpolicy::sim
