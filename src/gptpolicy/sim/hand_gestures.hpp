// Gestures of the simulated human hand (issue 13): beside the grasping hand of the human
// demonstrator, a pointing hand (index finger straight along the pointing direction, the other
// fingers curled into the palm, thumb tucked) and an "OK" sign (thumb and index tips touching in
// a ring, the other three fingers extended and spread), all primitive geoms in skin colour in the
// one mocap body of human_hand_xml(..., with_gestures = true). One gesture shows at a time: the
// others' geoms sit in a geom group the renderer does not draw and collide with nothing.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "gptpolicy/sim/human_demonstrator.hpp"

namespace gptpolicy::sim {

class SimRobot;

enum class HandGesture { grasp, point, ok };

//! "grasp", "point", "ok".
const char* gesture_name(HandGesture gesture);

//! Skin of every hand geom (pinker than the table's wood so that skin and table stay apart).
inline constexpr const char* kHumanSkinRgba = "0.9 0.6 0.5 1";
inline constexpr const char* kHumanSkinShadeRgba = "0.84 0.55 0.46 1";

//! Geom names of the pointing and OK hands start with these; the grasping hand's do not.
inline constexpr const char* kPointGeomPrefix = "human_point_";
inline constexpr const char* kOkGeomPrefix = "human_ok_";

//! MuJoCo's default visualisation draws geom groups 0-2; hidden gesture geoms go to this one.
inline constexpr int kHiddenGestureGroup = 3;

//! The pointing and OK hands' geoms, in the hand body's frame, hidden (inserted into the hand
//! body by human_hand_xml with gestures). The pointing hand's origin is the tip of the index
//! finger, its x axis along the finger, z out of the back of the hand; the OK hand's origin is
//! the middle of the ring, x along the three extended fingers, z out of the palm.
std::string gesture_geoms_xml();

//! Shows one gesture (its geoms drawn and colliding like the table's objects) and hides the
//! others, in the robot's own mjModel. Throws std::runtime_error when the scene's hand has no
//! gesture geoms (human_hand_xml without gestures).
void set_hand_gesture(SimRobot& robot, HandGesture gesture);

//! The gesture shown now, read from the model (which geoms are drawn). Throws like
//! set_hand_gesture.
HandGesture hand_gesture(const SimRobot& robot);

//! Geom ids of the gesture shown now (drawn and colliding).
std::vector<int> shown_hand_geoms(const SimRobot& robot);

//! Puts the hand's mocap body at a pose (the gesture's origin at position, oriented by yaw and
//! pitch as hand_orientation); the scene's kinematics follow at the next physics step.
void set_hand_pose(SimRobot& robot, const HandKeyframe& pose);

//! The pose of the pointing hand with its fingertip at `fingertip` and the index finger along
//! the line to `target` (yaw about the vertical, pitch down to it; |pitch| <= pi/2).
HandKeyframe pointing_pose(const Eigen::Vector3d& fingertip, const Eigen::Vector3d& target);

//! Points of the gesture's shape in the hand frame with a radius each, a coarse hull of its
//! geoms for clearance tests before the hand moves: sphere centres along the capsules and the
//! palm (every geom's surface lies within its sphere).
struct HandHullSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double radius = 0.0;
};
std::vector<HandHullSphere> gesture_hull(HandGesture gesture);

//! Minimum-jerk blend of two hand poses (position, yaw the short way round, pitch) at u in
//! [0, 1]; the rest of the keyframe comes from `to`.
HandKeyframe blend_hand_poses(const HandKeyframe& from, const HandKeyframe& to, double u);

}  // namespace gptpolicy::sim
