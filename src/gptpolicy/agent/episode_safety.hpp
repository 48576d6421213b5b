// The safety layer of one episode (issue 16): the collision model built from the embodiment
// profile, the run-time monitor given to the robot, the switches and the per-episode counts
// that status.json reports. Test-only: GPTPOLICY_TEST_ONLY_DISABLE_SAFETY=1 turns the plan
// checks and the monitor's interventions off (contacts are still counted).
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/safety/collision_model.hpp"
#include "gptpolicy/safety/runtime_monitor.hpp"
#include "gptpolicy/safety/trajectory_check.hpp"

namespace gptpolicy::agent {

//! The environment variable of the test-only switch.
inline constexpr const char* kDisableSafetyEnv = "GPTPOLICY_TEST_ONLY_DISABLE_SAFETY";

class EpisodeSafety {
 public:
  //! Builds the collision model from the profile (profile.model, profile.urdf, the arms and
  //! their mounts, profile.safety); reads the test-only switch and warns on stderr when it is
  //! set. The profile must outlive this. Throws std::runtime_error for a broken model.
  explicit EpisodeSafety(const robot::RobotProfile& profile);

  const safety::CollisionModel& model() const { return *model_; }
  //! The arms' bases moved with a mobile body (issue 14): checks and the monitor use these.
  void update_mounts(const std::vector<geometry::Pose>& mounts) { model_->set_mounts(mounts); }
  //! Separation queries at other mounts (a body motion's samples); restore with update_mounts.
  safety::CollisionModel& mutable_model() { return *model_; }
  safety::RuntimeMonitor& monitor() { return *monitor_; }
  const safety::RuntimeMonitor& monitor() const { return *monitor_; }

  //! Whether accepted plans are checked before they are sent (off only in tests).
  bool plan_checks() const { return plan_checks_; }
  void set_plan_checks(bool on) { plan_checks_ = on; }
  //! Whether the monitor may stop an execution (off only in tests).
  bool interventions() const { return interventions_; }
  void set_interventions(bool on) { interventions_ = on; }

  void count_rejection(safety::SafetyRejectionReason reason);
  void count_plan(const safety::SafetyVerdict& verdict);
  void count_recovery() { ++recoveries_; }
  //! A motion request refused because a hand was in the shared workspace (issue 13).
  void count_human_refusal() { ++human_refusals_; }
  int human_refusals() const { return human_refusals_; }
  const std::map<std::string, int>& rejections() const { return rejections_; }
  int recoveries() const { return recoveries_; }

  //! A new episode: every count back to zero.
  void reset();
  //! status.json's "safety" block; a robot server's own monitor counts replace this side's
  //! (the server runs the monitor at its control ticks).
  nlohmann::json status_json(
      const std::optional<safety::SafetyCounters>& backend_counters = std::nullopt) const;

 private:
  std::unique_ptr<safety::CollisionModel> model_;
  std::unique_ptr<safety::RuntimeMonitor> monitor_;
  bool plan_checks_ = true, interventions_ = true;
  std::map<std::string, int> rejections_;
  int plan_near_misses_ = 0, plans_checked_ = 0, recoveries_ = 0, human_refusals_ = 0;
  double plan_min_separation_m_ = 1e9;
};

//! True when GPTPOLICY_TEST_ONLY_DISABLE_SAFETY is set to 1.
bool safety_disabled_by_environment();

}  // namespace gptpolicy::agent
