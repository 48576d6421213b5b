#include "gptpolicy/safety/runtime_monitor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gptpolicy::safety {

namespace {

// Counters start at this "never measured" separation; on the wire it is null.
constexpr double kUnmeasured = 1e9;

nlohmann::json metres_or_null(double x) {
  return std::isfinite(x) && x < kUnmeasured ? nlohmann::json(x) : nlohmann::json(nullptr);
}

}  // namespace

nlohmann::json Intervention::to_json() const {
  return {{"reason", reason},
          {"body_a", body_a},
          {"body_b", body_b},
          {"separation_m", separation_m},
          {"time_s", time_s}};
}

nlohmann::json SafetyCounters::to_json() const {
  return {{"interventions", interventions},
          {"arm_arm_contacts", arm_arm_contacts},
          {"near_misses", near_misses},
          {"min_separation_m", metres_or_null(min_separation_m)},
          {"human_stops", human_stops}};
}

namespace {

// The measured arm-arm separation, or +inf when it cannot be computed (one arm, joints that
// do not fit the model): the monitor then relies on the sensed contacts alone.
Separation measured_separation(const CollisionModel& model, const TickMeasurement& m,
                               CollisionScratch& scratch) {
  Separation none;
  none.distance_m = std::numeric_limits<double>::infinity();
  if (model.arm_names().size() < 2 || m.joints.size() != model.arm_names().size()) return none;
  for (const auto& q : m.joints)
    if (q.size() != model.arm_model().dof() || !q.allFinite()) return none;
  // The near-miss distance is the farthest the counters need exactly.
  const auto& st = model.settings();
  const double cutoff = std::max({st.near_miss_m, st.hard_margin_m, st.min_separation_m});
  const auto sep = model.arm_arm_separation(m.joints, cutoff, scratch);
  return sep.valid ? sep : none;
}

}  // namespace

void RuntimeMonitor::update(const TickMeasurement& m, double separation) {
  // Unknown contact sensing (-1): a measured overlap of the geometry stands for a contact.
  const bool contact = m.arm_arm_contacts > 0 || (m.arm_arm_contacts < 0 && separation <= 0.0);
  if (contact && !in_contact_) ++counters_.arm_arm_contacts;
  in_contact_ = contact;
  const bool near = separation < model_.settings().near_miss_m;
  if (near && !in_near_miss_) ++counters_.near_misses;
  in_near_miss_ = near;
  // Only measurements, never the bounds between them, make the smallest separation.
  if (measured_now_ && std::isfinite(separation))
    counters_.min_separation_m = std::min(counters_.min_separation_m, separation);
}

Separation RuntimeMonitor::measure(const TickMeasurement& m) {
  const auto& st = model_.settings();
  if (m.time_s >= next_measure_s_ || m.time_s < last_time_s_) {
    last_ = measured_separation(model_, m, scratch_);
    last_time_s_ = m.time_s;
    measured_now_ = true;
    // Far apart: the gap cannot shrink to the near-miss distance before this time.
    next_measure_s_ = std::isfinite(last_.distance_m) && last_.distance_m > st.near_miss_m
                          ? m.time_s + (last_.distance_m - st.near_miss_m) / st.max_closing_speed_mps
                          : m.time_s;
    return last_;
  }
  // A lower bound of the separation now, from the last measurement and the closing speed.
  measured_now_ = false;
  Separation bound = last_;
  bound.exact = false;
  bound.distance_m = last_.distance_m - (m.time_s - last_time_s_) * st.max_closing_speed_mps;
  return bound;
}

std::optional<Intervention> RuntimeMonitor::check(const TickMeasurement& m) {
  const Separation sep = measure(m);
  update(m, sep.distance_m);
  Intervention out;
  out.body_a = sep.a.name;
  out.body_b = sep.b.name;
  out.separation_m = std::isfinite(sep.distance_m) ? sep.distance_m : 0.0;
  out.time_s = m.time_s;
  if (in_contact_) {
    out.reason = "arm_arm_contact";
  } else if (sep.distance_m < model_.settings().hard_margin_m) {
    out.reason = "separation";
  } else if (m.human_in_workspace) {
    out.reason = "human_in_workspace";
    out.body_b = "human_hand";
    ++counters_.human_stops;
  } else {
    return std::nullopt;
  }
  ++counters_.interventions;
  return out;
}

void RuntimeMonitor::observe(const TickMeasurement& m) { update(m, measure(m).distance_m); }

void RuntimeMonitor::reset() {
  counters_ = SafetyCounters{};
  in_contact_ = in_near_miss_ = false;
  last_ = Separation{};
  last_time_s_ = 0.0;
  next_measure_s_ = -1e300;
}

}  // namespace gptpolicy::safety
