// Pointed Fruit Pickup (kind "pointed_fruit", paper Case 10, issue 13): five fruits
// (arrange_fruit's four and one more) around a plate; a simulated person across the table points at
// a seeded 2-4 of them one at a time and, after the last is on the plate, shows an OK sign. The
// robot must put exactly the pointed fruits on the plate and end the episode without moving after
// the OK.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "gptpolicy/sim/hand_gestures.hpp"
#include "gptpolicy/sim/scene_actor.hpp"
#include "gptpolicy/sim/task.hpp"
#include "gptpolicy/sim/tasks/arrange_fruit.hpp"

namespace gptpolicy::sim::tasks {

//! The simulated person's behaviour (the file's "partner"; ranges are drawn from the seed).
struct PointingPartnerSpec {
  std::array<int, 2> count{2, 4};  //!< how many fruits it points at
  std::array<double, 2> reaction_s{1.0, 3.0};
  std::array<double, 2> move_s{2.0, 4.0};  //!< into the pointing / OK pose, and back
  std::array<double, 2> point_hold_s{3.0, 5.0};
  std::array<double, 2> ok_hold_s{4.0, 6.0};
  std::array<double, 2> fingertip_distance_m{0.09, 0.12};  //!< fingertip to the fruit's centre
  std::array<double, 2> elevation_rad{0.6, 0.8};  //!< of the finger's line above the horizontal
  Eigen::Vector3d ok_position{0.46, 0.0, 0.24};   //!< the ring's middle over the table (world)
  double arm_clearance_m = 0.06;     //!< the hand's path stays this far from every arm geom
  double withdrawn_min_z_m = 0.12;   //!< arms count as withdrawn with every TCP this high ...
  double still_speed_mps = 0.03;     //!< ... and slower than this
  double repoint_after_idle_s = 15;  //!< points again when the arms stood still this long
  bool say_last_one = true;          //!< "That was the last one." with the OK sign
  //! The shared workspace over the table (world): the hand counts as in it while any part is.
  Eigen::Vector3d workspace_min{-0.2, -0.65, -0.05}, workspace_max{0.52, 0.65, 0.6};
};

struct PointedFruitSpec {
  std::vector<FruitSpec> fruits;  //!< the arrange_fruit file's, then "more_fruits"
  double plate_radius_m = 0.11, plate_height_m = 0.015, plate_mass_kg = 0.5, plate_friction = 0.5;
  Eigen::Vector4d plate_rgba{0.93, 0.93, 0.9, 1.0};
  std::array<double, 2> plate_x{0.27, 0.31}, plate_y{-0.03, 0.03};
  std::array<double, 2> fruit_x{0.14, 0.44}, fruit_y{-0.36, 0.36};
  double clearance_m = 0.03;  //!< between footprints, and a fruit's from the plate's rim
  Eigen::Vector2d base_left{0.0, 0.25}, base_right{0.0, -0.25};
  double reach_m = 0.42;  //!< every fruit within this of an arm base
  PointingPartnerSpec partner;
  // The check's thresholds.
  double rest_height_tolerance_m = 0.008;  //!< a fruit's base above the plate's top
  double edge_margin_m = 0.01;             //!< its centre inside the plate's radius minus this
  double tilt_tolerance_rad = 0.349066;
  double still_after_ok_m = 0.01;  //!< the most any TCP may move after the OK sign began
};

class PointedFruitTask : public Task {
 public:
  //! Reads "fruits_from_task" (a task of kind "fruit" whose fruits it takes), "more_fruits",
  //! "plate", "layout", "partner" and "success"; throws std::runtime_error naming the field.
  PointedFruitTask(const nlohmann::json& spec, TaskInfo info,
                   std::vector<FruitSpec> borrowed_fruits);
  const PointedFruitSpec& spec() const { return spec_; }

  //! The fruits, the plate and the hand with its gestures.
  std::string objects_xml() const override;
  //! Plate and fruits at seeded places, arms home, the hand at rest, the task monitor on.
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  //! Success: the OK sign was shown, every pointed fruit rests on the plate released, no other
  //! fruit is on it, no TCP moved more than still_after_ok_m after the OK began. Progress:
  //! (pointed fruits on the plate - other fruits on it) / pointed count, floored at 0.
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;
  std::unique_ptr<SceneActor> make_actor(SimRobot& robot, std::uint32_t seed) const override;

  //! The fruits the partner points at for a seed, in order.
  std::vector<std::string> pointing_order(std::uint32_t seed) const;
  //! Plate centre (x, y) and the fruits' places (x, y, yaw; in the order of spec().fruits).
  Eigen::Vector2d plate_place(std::uint32_t seed) const;
  FruitLayout fruit_layout(std::uint32_t seed) const;
  //! The seed reset() used (a task mark); throws std::logic_error for a scene it did not reset.
  static std::uint32_t seed_of(const SimRobot& robot);
  //! A fruit rests on the plate: base within the tolerance of its top, centre inside the radius
  //! minus the margin, upright, touched by no arm.
  bool on_plate(const SimRobot& robot, const std::string& fruit) const;
  const FruitSpec& fruit(const std::string& name) const;

 private:
  PointedFruitSpec spec_;
};

//! The simulated person of an episode: seeded order and timing; points at one fruit at a time
//! (index finger towards it from the human's side, held), waits for it to be on the plate and the
//! arms withdrawn, and after the last one shows the OK sign. Waits for the arms to be clear of
//! its hand's path before every move and pauses a move when an arm comes near.
class PointingPartner : public SceneActor {
 public:
  PointingPartner(const PointedFruitTask& task, SimRobot& robot, std::uint32_t seed);
  void step(SimRobot& robot) override;
  bool in_workspace() const override { return in_workspace_; }
  std::vector<ActorMessage> take_messages() override;
  //! order, points (fruit, times, fingertip, repeats), ok (times), finished.
  nlohmann::json record() const override;

  const std::vector<std::string>& order() const { return order_; }
  //! The fruit the hand points at now (held at its pose), else "".
  std::string pointing_at() const;
  //! The fruit the person has pointed at (the hand reached its pointing pose) and waits for on
  //! the plate; "" before the first point, while it comes in, and once every one is placed.
  std::string shown_target() const;
  //! The OK sign has begun (the hand took the OK shape to come in).
  bool ok_begun() const { return ok_begun_s_ >= 0; }
  bool finished() const { return phase_ == Phase::finished; }
  //! Ready to move (or paused in a move) but an arm is in the way (privileged, for the oracle).
  bool waiting_for_arms() const { return blocked_ || paused_; }
  //! The fruit it points at or will point at next ("" once the OK sign is due).
  const std::string& next_target() const { return target_; }

 private:
  enum class Phase { waiting, reacting, moving_in, holding, moving_out, finished };
  struct Point {
    std::string fruit;
    double cue_s = 0, start_s = 0, hold_s = -1, leave_s = -1, back_s = -1;
    Eigen::Vector3d fingertip = Eigen::Vector3d::Zero();
    bool repeat = false;
    bool aborted = false;  //!< turned back on the way in (an arm in the way)
  };
  const PointedFruitTask& task_;
  std::vector<std::string> order_;
  std::mt19937 rng_;
  std::vector<int> arm_bodies_;
  std::vector<int> tcp_sites_;
  std::vector<Eigen::Vector3d> last_tcp_;
  double last_sample_s_ = -1;
  double still_since_s_ = 0;  //!< the arms have been still since (else -1)
  bool withdrawn_ = false;
  Phase phase_ = Phase::waiting;
  std::size_t next_ = 0;  //!< index in order_ of the fruit to point at next
  std::string target_;
  bool showing_ok_ = false;
  double cue_s_ = 0, react_until_s_ = 0;
  HandKeyframe from_, to_;
  HandGesture gesture_ = HandGesture::grasp;
  double move_s_ = 0, move_done_s_ = 0;  //!< duration and progress (paused time not counted)
  bool paused_ = false;                  //!< an arm is near the rest of the hand's path
  bool blocked_ = false;                 //!< due to move, no path clear of the arms
  double paused_since_s_ = 0;
  double hold_until_s_ = 0;
  double ok_begun_s_ = -1;
  std::vector<Point> points_;
  nlohmann::json ok_record_ = nullptr;
  std::vector<ActorMessage> messages_;
  bool in_workspace_ = false;
  std::uint64_t steps_ = 0;

  void sense_arms(SimRobot& robot);
  //! The pose to point at fruit from, clear of the other fruits' line and of the arms; false
  //! when the arms block every approach.
  bool choose_pointing_pose(SimRobot& robot, const std::string& fruit, HandKeyframe& pose);
  bool path_clear(SimRobot& robot, const HandKeyframe& from, const HandKeyframe& to,
                  HandGesture gesture, double from_u) const;
  void start_move(SimRobot& robot, const HandKeyframe& to, HandGesture gesture, double duration);
  bool hand_in_workspace(const HandKeyframe& pose, HandGesture gesture) const;
  double draw(const std::array<double, 2>& range);
};

//! The registered factory of kind "pointed_fruit" (task.cpp).
std::unique_ptr<Task> make_pointed_fruit_pickup(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
