// A simulated human demonstrator (issue 12): a skin-coloured hand and forearm of primitive
// geometry, a MuJoCo mocap body driven along a task's scripted, seeded keyframes, that grasps by
// switching on a weld equality between the hand and a body it touches, filmed from a
// third-person camera ("human_view"). The arms stay at home and never move; the video is the
// human_video reference of a task (`gptpolicy demo human`).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::sim {

class SimRobot;
class Task;

//! One keyframe of the hand's path (world frame). The hand's grasp point (between thumb and
//! fingers, under the palm) moves there in duration_s along a minimum-jerk path, then the
//! grasp/release happens.
struct HandKeyframe {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  //!< grasp point, world (m)
  double yaw = 0.0;    //!< heading of the fingers about the world vertical (rad; 0: +x)
  double pitch = 0.0;  //!< fingers tilted down by this (rad; 0: palm down, fingers level)
  double duration_s = 1.0;  //!< from the previous keyframe (the first: from the hand's rest)
  std::string grasp;  //!< at arrival: weld this body to the hand if the hand is within reach
  bool release = false;  //!< at arrival: let go of whatever the hand holds
  std::string note;      //!< what the human does now (the demonstration's stage annotation)
};

//! A task's scripted human demonstration.
struct HumanScript {
  std::vector<HandKeyframe> keyframes;
  double hold_end_s = 1.0;  //!< still time after the last keyframe
};

//! The bodies a human may grasp must have welds compiled in; the hand's MJCF (a mocap body with
//! its geoms, the "human_view" camera, one inactive weld per graspable body) appended to a task's
//! objects. graspable: body names of the task's objects.
std::string human_hand_xml(const std::vector<std::string>& graspable);

//! How a human demonstration is made.
struct HumanDemoOptions {
  std::uint32_t seed = 1000;
  double fps = 15.0;             //!< video frames per simulated second
  int width = 640, height = 480;
  double grasp_reach_m = 0.03;   //!< a grasp takes when the body is this close to the grasp point
};

//! What a human demonstration produced.
struct HumanDemoResult {
  std::filesystem::path video;   //!< DIR/human.mp4 (H.264, yuv420p)
  double duration_s = 0.0;
  int frames = 0;
  std::vector<std::string> grasped;  //!< bodies the hand held at some time
  nlohmann::json manifest;           //!< DIR/human.json as written
};

//! Renders task's human demonstration for seed into dir (created; must not hold one already):
//! human.mp4, human.json (task, seed, robot, duration, fps, notes with times, grasps, arm joint
//! travel), stages.json. Throws std::invalid_argument for a task without a human script,
//! std::runtime_error for a failed simulation or encoding (dir removed again).
HumanDemoResult render_human_demo(const Task& task, const robot::RobotProfile& profile,
                                  const HumanDemoOptions& options,
                                  const std::filesystem::path& dir);

}  // namespace gptpolicy::sim
