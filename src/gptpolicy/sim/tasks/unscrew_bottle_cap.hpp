// Unscrew Bottle Cap (kind "bottle_cap"): a heavy bottle standing on the table with a cap on a
// screw thread. The thread is a hidden nut body inside the bottle's neck (a hinge about the
// bottle axis and a slide along it, coupled by a joint equality: rise = pitch * turns) and a weld
// holding the free cap to the nut. When the nut reaches the thread's end the task monitor
// switches the weld off, and the cap is a free body. MuJoCo 2.2.2 keeps eq_active in mjModel
// (mjData has none), and each SimRobot compiles its own model, so the switch is per episode.
#pragma once

#include <memory>
#include <string>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

//! The scene's numbers (assets/tasks/unscrew_bottle_cap.json "bottle", "cap", "thread",
//! "placement", "success").
struct BottleCapSpec {
  double bottle_radius = 0.035, bottle_height = 0.06, bottle_mass = 0.8;
  double neck_radius = 0.0135, neck_height = 0.012, shoulder_radius = 0.022,
         shoulder_height = 0.012;
  double cap_radius = 0.016, cap_half_height = 0.011, cap_mass = 0.01;
  double pitch_m = 0.003;          //!< rise per turn
  double turns = 2.25;             //!< turns until the thread runs out
  double frictionloss_nm = 0.006;  //!< dry friction of the thread (N m)
  double damping_nms = 0.001;
  double cap_gap_m = 0.0005;  //!< cap bottom above the neck top when seated
  double x_low = 0.3, x_high = 0.4, y_abs_low = 0.06, y_abs_high = 0.14;
  double separation_min_m = 0.06;  //!< cap's horizontal distance from the bottle axis
  double bottle_tilt_max_rad = 0.174533;
  double bottle_rest_height_tolerance_m = 0.005;
  //! The cap rests on the table: its centre between min and max of (half height, radius)
  //! above the table top, give or take this (upright, on its side or tilted between).
  double cap_rest_height_tolerance_m = 0.005;
  double thread_end_tolerance_rad = 0.01;  //!< the weld is released this close to the end
  //! World height of the cap's centre when seated (bottle base at z = 0).
  double seated_cap_z() const {
    return bottle_height + shoulder_height + neck_height + cap_gap_m + cap_half_height;
  }
  double neck_top_z() const { return bottle_height + shoulder_height + neck_height; }
  double thread_end_rad() const { return 2.0 * 3.14159265358979323846 * turns; }
};

class UnscrewBottleCapTask : public Task {
 public:
  //! Reads the kind's fields of spec; throws std::runtime_error naming the field.
  UnscrewBottleCapTask(const nlohmann::json& spec, TaskInfo info);
  const BottleCapSpec& spec() const { return spec_; }

  std::string objects_xml() const override;
  //! Bottle at a seeded spot on one side (seeded), cap seated, weld on, thread at 0.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Success: thread run out, cap at least separation_min_m from the bottle axis, resting on
  //! the table and touching nothing else (not the bottle, not a finger), bottle upright and
  //! resting on the table. Progress: 0.9 x the thread share
  //! unwound + 0.1 when the cap is separated; 1 only on success.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;

  //! Turns unscrewed so far (the nut's hinge / 2 pi).
  static double turns_unscrewed(const SimRobot& robot);
  //! Whether the weld holding the cap on the thread is on.
  static bool cap_on_thread(const SimRobot& robot);
  //! Switches the cap's weld (task resets, tests); per model, i.e. per SimRobot.
  static void set_cap_on_thread(SimRobot& robot, bool on);

 private:
  BottleCapSpec spec_;
  nlohmann::json oracle_;  //!< the oracle's parameters (stroke, centre offset, max twists)
};

//! The kind's factory for task_kinds().
std::unique_ptr<Task> make_unscrew_bottle_cap(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
