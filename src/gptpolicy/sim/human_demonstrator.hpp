// A simulated human demonstrator (issue 12): a skin-coloured hand and forearm of primitive
// geometry, a MuJoCo mocap body driven along a task's scripted, seeded keyframes, that grasps by
// switching on a weld equality between the hand and a body it touches, filmed from a
// third-person camera ("human_view"). The arms stay at home and never move; the video is the
// human_video reference of a task (`gptpolicy demo human`).
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::sim {

class SimRobot;
class Task;

//! One keyframe of the hand's path (world frame). The hand's grasp point (between thumb and
//! fingers, under the palm) moves there in duration_s along a minimum-jerk path, then the
//! grasp/release happens.
struct HandKeyframe {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  //!< grasp point, world (m)
  double yaw = 0.0;         //!< heading of the fingers about the world vertical (rad; 0: +x)
  double pitch = 0.0;       //!< fingers tilted down by this (rad; 0: palm down, fingers level)
  double duration_s = 1.0;  //!< from the previous keyframe (the first: from the hand's rest)
  std::string grasp;        //!< at arrival: weld this body to the hand if the hand is within reach
  bool release = false;     //!< at arrival: let go of whatever the hand holds
  std::string note;         //!< what the human does now (the demonstration's stage annotation)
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

//! The same hand with its contacts excluded from the named bodies (the arms': see
//! robot_body_names); render_human_demo builds its scene with this.
std::string human_hand_xml(const std::vector<std::string>& graspable,
                           const std::vector<std::string>& no_contact_bodies);

//! with_gestures: the pointing and OK hands' geoms too, hidden until set_hand_gesture shows one
//! (hand_gestures.hpp); the grasping hand shows first.
std::string human_hand_xml(const std::vector<std::string>& graspable,
                           const std::vector<std::string>& no_contact_bodies, bool with_gestures);

//! The hand's mocap body (its origin is the grasp point) and the third-person camera.
inline constexpr const char* kHumanHandBody = "human_hand";
inline constexpr const char* kHumanViewCamera = "human_view";

//! The inactive weld equality between the hand and a graspable body ("human_grasp_<body>").
std::string human_weld_name(const std::string& body);

//! Every body of the profile's arms in the scene ("left_base", "left_link_1", ...), read from
//! the arm template of profile.mjcf. Throws std::runtime_error when the template is unreadable.
std::vector<std::string> robot_body_names(const robot::RobotProfile& profile);

//! The pose the hand starts at and returns to: off to the side of the table, on the human's
//! side (+x), fingers pointing at the robot (yaw pi).
HandKeyframe human_rest_pose();

//! Distance from a world point to the nearest of the body's collision geoms (0 inside one):
//! closed form for box, sphere, capsule, cylinder, ellipsoid (approximate), the bounding sphere
//! for other shapes; the body's origin when it has no collision geom. Needs mj_forward'ed data.
double body_surface_distance(const mjModel* m, const mjData* d, int body,
                             const Eigen::Vector3d& point);

//! World orientation of the hand for a heading and a downward tilt of the fingers.
Eigen::Quaterniond hand_orientation(double yaw, double pitch);

//! Encodes JPEG files (in order) at fps into an H.264 MP4; returns why it failed, or "" when the
//! file is written. sim/ does not encode video itself: the caller passes record::encode_video.
using HumanVideoEncoder = std::function<std::string(const std::vector<std::filesystem::path>& jpegs,
                                                    double fps, const std::filesystem::path& out)>;

//! How a human demonstration is made.
struct HumanDemoOptions {
  HumanVideoEncoder encode_video;  //!< required
  std::uint32_t seed = 1000;
  double fps = 15.0;  //!< video frames per simulated second
  int width = 640, height = 480;
  double grasp_reach_m = 0.03;       //!< a grasp takes when the body's surface is this close to the
                                     //!< grasp point (body_surface_distance)
  double min_duration_s = 10.0;      //!< a shorter script is padded with still time at the end
  std::ostream* progress = nullptr;  //!< a line per stage and every tenth of the frames
};

//! A grasp or release of the hand as it happened.
struct HandGraspEvent {
  double t_s = 0.0;  //!< demonstration time
  std::string body;
  bool release = false;
  bool taken = false;       //!< a grasp: the weld switched on
  double distance_m = 0.0;  //!< a grasp: grasp point to the body's surface when it was tried
  std::string why;          //!< a grasp not taken: the reason
};

//! A stage note of the script at the time its motion starts.
struct HandNote {
  double t_s = 0.0;
  std::string tool;  //!< "move", "grasp" or "release": what the keyframe ends with
  std::string note;
};

//! Plays a human script on a scene that holds the hand (human_hand_xml): a still lead-in at
//! the rest pose, minimum-jerk segments through the keyframes, the grasps and releases at their
//! arrivals, the way back to rest and the still end; physics only (render_human_demo films it).
class HumanHandPlayer {
 public:
  static constexpr double kLeadIn_s = 0.5;  //!< still at rest before the first motion
  //! Throws std::runtime_error naming the keyframe and field of a malformed script, or when the
  //! scene has no hand.
  HumanHandPlayer(SimRobot& robot, HumanScript script, double grasp_reach_m,
                  double min_duration_s = 10.0);
  double duration_s() const { return duration_s_; }
  //! Demonstration time now (0 at construction).
  double time_s() const;
  //! Steps the physics (hand on its path, grasps and releases when due) up to t_s.
  void advance_to(double t_s);
  //! Without stepping: the grasps and releases due by t_s, then the hand where the path puts it
  //! one physics step later (a scene actor calls it after every step the simulator takes).
  void follow(double t_s);
  //! Where the path puts the hand at demonstration time t_s.
  HandKeyframe pose_at(double t_s) const;
  const std::vector<HandGraspEvent>& events() const { return events_; }
  const std::vector<HandNote>& notes() const { return notes_; }
  //! Bodies welded to the hand now.
  const std::vector<std::string>& held() const { return held_; }

 private:
  struct Segment {
    HandKeyframe from, to;
    double start_s = 0.0, end_s = 0.0;
    int keyframe = -1;  //!< index in the script, -1 for the lead-in and the way back
  };
  SimRobot& robot_;
  HumanScript script_;
  double reach_m_;
  double start_s_ = 0.0;  //!< simulator time at demonstration time 0
  double duration_s_ = 0.0;
  std::vector<Segment> segments_;
  std::size_t next_arrival_ = 0;  //!< first segment whose arrival is still to come
  int mocap_ = -1;
  std::vector<HandGraspEvent> events_;
  std::vector<HandNote> notes_;
  std::vector<std::string> held_;

  void set_hand(double t_s);
  void arrive(const Segment& s);
};

//! What a human demonstration produced.
struct HumanDemoResult {
  std::filesystem::path video;  //!< DIR/human.mp4 (H.264, yuv420p)
  double duration_s = 0.0;
  int frames = 0;
  std::vector<std::string> grasped;  //!< bodies the hand held at some time
  std::vector<std::string> missed;   //!< bodies of grasps that did not take
  std::vector<std::string> warnings;
  nlohmann::json manifest;  //!< DIR/human.json as written
};

//! Renders task's human demonstration for seed into dir (created; must not hold one already):
//! human.mp4, human.json (task, seed, robot, duration, fps, notes with times, grasps, arm joint
//! travel), stages.json. Throws std::invalid_argument for a task without a human script,
//! std::runtime_error for a failed simulation or encoding (dir removed again).
HumanDemoResult render_human_demo(const Task& task, const robot::RobotProfile& profile,
                                  const HumanDemoOptions& options,
                                  const std::filesystem::path& dir);

}  // namespace gptpolicy::sim
