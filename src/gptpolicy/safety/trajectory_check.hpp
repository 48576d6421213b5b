// Plan-time safety (issue 16): every accepted plan of move_to, move_eef_chunk and check_path is
// checked before the robot sees it: the arms' time-synchronized joint trajectories together
// (arm-arm, arm-scene, fingertips against contact zones) with a minimum separation, the TCP
// workspace box per arm, the TCP travel per request and the joint-limit margin. A violation
// refuses the whole request, as a value with a reason code.
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/safety/collision_model.hpp"

namespace gptpolicy::safety {

enum class SafetyRejectionReason {
  collision,           //!< bodies overlap at a sample (distance <= 0)
  clearance,           //!< closer than min_separation_m, not touching
  workspace,           //!< a TCP sample outside its arm's workspace box
  tcp_travel,          //!< an arm's TCP path is longer than max_tcp_travel_m
  joint_limit_margin,  //!< a sample within joint_limit_margin_rad of a joint limit
};

//! The wire name ("collision", "clearance", "workspace", "tcp_travel", "joint_limit_margin").
std::string_view to_string(SafetyRejectionReason r);

struct SafetyRejection {
  SafetyRejectionReason reason = SafetyRejectionReason::collision;
  std::string message;  //!< for the model: what, where, and what to do instead
  std::string arm;      //!< the arm at fault ("" for an arm-arm pair)
  std::string body_a, body_b;  //!< the pair ("left/link_5", "scene/table"), collision/clearance
  double time_s = 0.0;         //!< from motion start
  int sample = -1;             //!< index into the checked sample times
  double distance_m = 0.0;     //!< separation found (collision, clearance)
  double limit = 0.0;          //!< the bound it broke (m or rad)
  nlohmann::json to_json() const;
};

//! The smallest separation of a kind of pair over the whole plan.
struct PairMinimum {
  std::string kind;            //!< "arm_arm", "arm_scene", "fingertip_zone"
  std::string body_a, body_b;  //!< the closest pair
  double distance_m = 0.0;
  double time_s = 0.0;
};

struct SafetyVerdict {
  bool accepted = false;
  std::optional<SafetyRejection> rejection;
  std::vector<PairMinimum> minima;  //!< per kind of pair present
  double min_separation_m = 0.0;    //!< smallest of the minima (arm-arm and arm-scene)
  bool near_miss = false;           //!< min_separation_m < near_miss_m
  int samples_checked = 0;          //!< configurations checked (union of both arms' times)
  nlohmann::json to_json() const;   //!< {"collision_checked": true, "min_separation_m", ...}
};

struct CheckScratch {
  CollisionScratch collision;
  std::vector<double> times;
  std::vector<Eigen::VectorXd> joints;
};

//! Checks an accepted plan from the measured joints (one per arm slot; arms that do not move
//! stay there). The checked times are the union of every moving arm's sample times, so both
//! arms are compared at the same instants; between samples motion is within the planner's
//! sampling step. A plan that is not accepted is returned as not accepted, unchecked.
SafetyVerdict check_plan(const CollisionModel& model, const motion::Plan& plan,
                         const std::vector<Eigen::VectorXd>& measured, CheckScratch& scratch);

}  // namespace gptpolicy::safety
