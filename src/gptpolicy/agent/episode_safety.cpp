#include "gptpolicy/agent/episode_safety.hpp"

#include "gptpolicy/robot/robot.hpp"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <iostream>

namespace gptpolicy::agent {

bool safety_disabled_by_environment() {
  const char* v = std::getenv(kDisableSafetyEnv);
  return v && std::strcmp(v, "1") == 0;
}

EpisodeSafety::EpisodeSafety(const robot::RobotProfile& profile) {
  safety::SafetySettings settings = profile.safety;
  if (safety_disabled_by_environment()) {
    plan_checks_ = interventions_ = false;
    settings.enabled = false;
    std::cerr << "WARNING: " << kDisableSafetyEnv
              << "=1: the safety layer is OFF (no collision checks of plans, no run-time "
                 "stops); for tests only, never on a real robot\n";
  }
  model_ = std::make_unique<safety::CollisionModel>(robot::build_collision_model(profile, settings));
  monitor_ = std::make_unique<safety::RuntimeMonitor>(*model_);
}

void EpisodeSafety::count_rejection(safety::SafetyRejectionReason reason) {
  ++rejections_[std::string(safety::to_string(reason))];
}

void EpisodeSafety::count_plan(const safety::SafetyVerdict& verdict) {
  ++plans_checked_;
  plan_near_misses_ += verdict.near_miss;
  if (!verdict.minima.empty())
    plan_min_separation_m_ = std::min(plan_min_separation_m_, verdict.min_separation_m);
}

void EpisodeSafety::reset() {
  monitor_->reset();
  rejections_.clear();
  plan_near_misses_ = plans_checked_ = recoveries_ = human_refusals_ = 0;
  plan_min_separation_m_ = 1e9;
}

nlohmann::json EpisodeSafety::status_json(
    const std::optional<safety::SafetyCounters>& backend_counters) const {
  const auto& c = backend_counters ? *backend_counters : monitor_->counters();
  nlohmann::json rejections = nlohmann::json::object();
  for (const auto& [reason, n] : rejections_) rejections[reason] = n;
  const auto distance = [](double d) { return d < 1e8 ? nlohmann::json(d) : nlohmann::json(); };
  return {{"collision_checked", plan_checks_},
          {"monitor_interventions_enabled", interventions_},
          {"rejections", rejections},
          {"interventions", c.interventions},
          {"near_misses", c.near_misses},
          {"arm_arm_contacts", c.arm_arm_contacts},
          {"min_separation_m", distance(c.min_separation_m)},
          {"plans_checked", plans_checked_},
          {"plan_near_misses", plan_near_misses_},
          {"plan_min_separation_m", distance(plan_min_separation_m_)},
          {"recoveries", recoveries_},
          {"human_in_workspace_refusals", human_refusals_},
          {"human_stops", c.human_stops}};
}

}  // namespace gptpolicy::agent
