// Run-time protection (issue 16): called by a robot backend at every control tick during an
// execution with what it measured; decides, independently of the model, to stop and hold.
// The simulator reports MuJoCo's arm-arm contacts; hardware reports what it can sense (joint
// positions at least). Counters are per episode.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "gptpolicy/safety/collision_model.hpp"

namespace gptpolicy::safety {

//! What a backend measured at one tick.
struct TickMeasurement {
  double time_s = 0.0;                      //!< robot clock
  std::vector<Eigen::VectorXd> joints;      //!< per arm slot, measured
  int arm_arm_contacts = 0;                 //!< contacts sensed between the arms (-1: unknown)
  bool human_in_workspace = false;          //!< a person's hand is in the shared workspace
};

//! Why the monitor stopped an execution.
struct Intervention {
  std::string reason;  //!< "arm_arm_contact", "separation" or "human_in_workspace"
  std::string body_a, body_b;
  double separation_m = 0.0;
  double time_s = 0.0;
  nlohmann::json to_json() const;
};

//! Per-episode counts reported in status.json's "safety" block.
struct SafetyCounters {
  int interventions = 0;
  int arm_arm_contacts = 0;  //!< contact events (a run of ticks in contact counts once)
  int near_misses = 0;       //!< measured separation under near_miss_m (events, as contacts)
  double min_separation_m = 1e9;  //!< smallest measured arm-arm separation
  int human_stops = 0;            //!< interventions because a hand entered the workspace
  nlohmann::json to_json() const;
};

class RuntimeMonitor {
 public:
  //! The model must outlive the monitor.
  explicit RuntimeMonitor(const CollisionModel& model) : model_(model) {}
  virtual ~RuntimeMonitor() = default;

  //! One tick: updates the counters; an intervention when the arms touch, their measured
  //! separation is under hard_margin_m, or a hand is in the shared workspace. The caller stops
  //! and holds on an intervention.
  //! Virtual: a robot server adds its watchdog and feedback to the ticks (robot/bridge).
  virtual std::optional<Intervention> check(const TickMeasurement& m);
  //! Counts a tick outside an execution (gripper moves, holds): contacts and near misses only.
  virtual void observe(const TickMeasurement& m);

  const SafetyCounters& counters() const { return counters_; }
  void reset();  //!< a new episode

 private:
  void update(const TickMeasurement& m, double separation);
  const CollisionModel& model_;
  CollisionScratch scratch_;
  SafetyCounters counters_;
  //! The separation last measured and no exact measurement needed before this time: the arms
  //! cannot close the gap to near_miss_m sooner at max_closing_speed_mps (sensed contacts are
  //! still looked at every tick).
  Separation measure(const TickMeasurement& m);
  Separation last_;
  double last_time_s_ = 0.0;
  double next_measure_s_ = -1e300;
  bool measured_now_ = false;  //!< this tick's separation was measured, not bounded
  bool in_contact_ = false, in_near_miss_ = false;
};

}  // namespace gptpolicy::safety
