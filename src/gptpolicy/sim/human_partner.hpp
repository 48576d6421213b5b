// A simulated human partner of an interactive task (issue 13), the reusable part: seeded
// human-like timing, the hand (human_hand_xml) playing a script with HumanHandPlayer as an
// action that enters the shared workspace, acts and leaves, the workspace test of the hand, the
// test that the arms are clear of a region (a person waits for the robot to withdraw), a queue
// of lines it says and a record of its actions with times. A task's partner derives from it and
// decides what to do when (idle()).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/scene_actor.hpp"

namespace gptpolicy::sim {

//! An axis-aligned box in the world frame (m).
struct WorldBox {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
  //! Distance from p to the box, 0 inside.
  double distance(const Eigen::Vector3d& p) const;
  //! {"lo": [x, y, z], "hi": [x, y, z]}; throws std::runtime_error naming the field.
  static WorldBox from_json(const nlohmann::json& j, const std::string& field);
  nlohmann::json to_json() const;
};

//! Distance from a geom (as posed in d) to a box, 0 when they overlap: spheres exactly, capsules
//! along their axis in steps of their radius, boxes on a grid of 27 points of their volume,
//! other shapes as their bounding sphere.
double geom_box_distance(const mjModel* m, const mjData* d, int geom, const WorldBox& box);

//! The hand's colliding geoms (palm, fingers, thumb, forearm) in the scene; empty without a hand.
std::vector<int> hand_geoms(const mjModel* m);

//! Whether any of the geoms overlaps the box.
bool geoms_in_box(const mjModel* m, const mjData* d, const std::vector<int>& geoms,
                  const WorldBox& box);

//! Human-like timing, drawn per action from the partner's seeded generator.
struct PartnerTiming {
  double reaction_min_s = 1.0, reaction_max_s = 3.0;  //!< from its cue to the hand's first motion
  double move_min_s = 2.0, move_max_s = 5.0;          //!< one action in total: enter, act, leave
  //! {"reaction_s": [lo, hi], "move_s": [lo, hi]} (each optional); throws std::runtime_error.
  static PartnerTiming from_json(const nlohmann::json& j, const std::string& field);
};

//! One action of the partner as it went (simulated times, s; -1: not yet).
struct PartnerAction {
  std::string what;
  double cue_s = -1.0;      //!< what it reacted to happened
  double start_s = -1.0;    //!< the hand left its rest
  double entered_s = -1.0;  //!< the hand first inside the workspace
  double left_s = -1.0;     //!< the hand outside the workspace again, after having entered
  double end_s = -1.0;      //!< the hand back at rest, the action over
  nlohmann::json detail = nlohmann::json::object();
};

class HumanPartner : public SceneActor {
 public:
  //! Plays the current action (or, at the decision period, calls idle()); tracks the workspace.
  void step(SimRobot& robot) final;
  bool in_workspace() const override { return in_workspace_; }
  std::vector<ActorMessage> take_messages() override;
  //! {"seed", "timing", "workspace", "actions": [...], "messages": [...]} and record_extra().
  nlohmann::json record() const override;
  const std::vector<PartnerAction>& actions() const { return actions_; }
  bool acting() const { return player_ != nullptr; }
  const WorldBox& workspace() const { return workspace_; }

 protected:
  //! robot holds the hand (human_hand_xml); workspace: the shared region the hand may enter.
  //! Throws std::runtime_error when the scene has no hand.
  HumanPartner(SimRobot& robot, std::uint32_t seed, PartnerTiming timing, WorldBox workspace,
               double grasp_reach_m = 0.03, double decision_period_s = 0.1);

  //! Every decision period while no action plays: look at the scene, maybe start_action().
  virtual void idle(SimRobot& robot) = 0;
  //! The hand left the workspace during the current action (after having entered it).
  virtual void left_workspace(SimRobot& /*robot*/, const PartnerAction& /*action*/) {}
  //! The current action is over, the hand at rest.
  virtual void finished(SimRobot& /*robot*/, const PartnerAction& /*action*/) {}
  //! The task's own fields of record().
  virtual nlohmann::json record_extra() const { return nlohmann::json::object(); }

  //! Plays script from now (the hand still for HumanHandPlayer::kLeadIn_s, then the keyframes;
  //! the last keyframe should be human_rest_pose()); the keyframes' durations are scaled so that
  //! they take move_s together. The action is recorded with its cue time.
  void start_action(SimRobot& robot, std::string what, HumanScript script, double move_s,
                    double cue_s, nlohmann::json detail = nlohmann::json::object());
  double draw_reaction_s();
  double draw_move_s();
  void say(double t_s, std::string text);
  std::mt19937& rng() { return rng_; }
  //! Whether every colliding geom of the arms (links and gripper) and every arm's TCP is at
  //! least clearance_m outside box.
  bool arms_clear_of(SimRobot& robot, const WorldBox& box, double clearance_m) const;
  //! Whether every arm joint (gripper fingers too) turns slower than max_speed_radps (rad/s, m/s
  //! for prismatic fingers): the robot has stopped, not only left.
  bool arms_still(SimRobot& robot, double max_speed_radps) const;
  //! Bodies the hand holds now.
  std::vector<std::string> held() const;

 private:
  std::uint32_t seed_;
  PartnerTiming timing_;
  WorldBox workspace_;
  double reach_m_;
  double period_s_;
  double next_idle_s_ = 0.0;
  std::mt19937 rng_;
  std::unique_ptr<HumanHandPlayer> player_;
  std::vector<int> hand_geoms_, arm_geoms_, tcp_sites_, arm_dofs_;
  bool in_workspace_ = false;
  std::vector<PartnerAction> actions_;
  std::vector<ActorMessage> said_, pending_;
};

}  // namespace gptpolicy::sim
