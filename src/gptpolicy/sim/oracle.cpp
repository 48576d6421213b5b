#include "gptpolicy/sim/oracle.hpp"

#include <cmath>

#include "gptpolicy/sim/oracle_calls.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

constexpr double kCruiseZ = 0.12;  //!< TCP height for transport
constexpr double kGraspClearance = 0.003;
constexpr double kPlaceDrop = 0.005;  //!< released this far above the table
constexpr double kPregrasp = 0.8;     //!< opening before a grasp
constexpr double kRelease = 0.7;      //!< opening at release: clears neighbours 6 cm away
//! Tool-down pose in an arm's base frame, reachable from home, away from the table's middle.
const Eigen::Vector3d kPark(0.3, 0.0, 0.15);

}  // namespace

PickPlaceOracle::PickPlaceOracle(const BlockArrangementTask& task, SimRobot& robot)
    : task_(task), robot_(robot), attempts_(task.blocks().size(), 0) {}

Eigen::Vector3d PickPlaceOracle::block_in_base(int block, int arm) const {
  const auto truth = robot_.body(task_.blocks()[static_cast<size_t>(block)].name);
  return robot_.profile().arms[static_cast<size_t>(arm)].base_in_world.inverse().transform(
      truth.pose.position);
}

Eigen::Vector3d PickPlaceOracle::target_in_base(int block, int arm) const {
  const auto& b = task_.blocks()[static_cast<size_t>(block)];
  const Eigen::Vector3d world(b.target->x(), b.target->y(), b.half_size.z());
  return robot_.profile().arms[static_cast<size_t>(arm)].base_in_world.inverse().transform(world);
}

bool PickPlaceOracle::in_place(int block) const {
  const auto& b = task_.blocks()[static_cast<size_t>(block)];
  const auto truth = robot_.body(b.name);
  const double err = (truth.pose.position.head<2>() - b.target->head<2>()).norm();
  double yaw = std::abs(quarter_turn_wrap(block_yaw(truth.pose.orientation) - b.target->z()));
  return err < 0.008 && yaw < 0.15 && std::abs(truth.pose.position.z() - b.half_size.z()) < 0.004;
}

bool PickPlaceOracle::pick_next_block() {
  for (size_t i = 0; i < task_.blocks().size(); ++i) {
    if (in_place(static_cast<int>(i)) || attempts_[i] >= 3) continue;
    ++attempts_[i];
    block_ = static_cast<int>(i);
    const auto pos = robot_.body(task_.blocks()[i].name).pose.position;
    arm_ = pos.y() >= 0.0 ? 0 : 1;  // the arm on the block's side
    if (robot_.profile().arms.size() < 2) arm_ = 0;
    phase_ = Phase::approach;
    retries_ = 0;
    return true;
  }
  return false;
}

std::string PickPlaceOracle::move(const std::vector<Eigen::Vector4d>& poses,
                                  const std::string& note) const {
  return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
}

std::string PickPlaceOracle::gripper(double opening, const std::string& note) const {
  return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
}

std::string PickPlaceOracle::done() const {
  return done_call("every block is at its place in the target layout",
                   "picked each block with the arm on its side");
}

std::string PickPlaceOracle::next_reply() {
  if (block_ < 0 && !pick_next_block()) return done();
  const auto& name = task_.blocks()[static_cast<size_t>(block_)].name;
  const auto tcp = robot_.measure()[static_cast<size_t>(arm_)].tcp.position;
  const Eigen::Vector3d b = block_in_base(block_, arm_);
  const double half = task_.blocks()[static_cast<size_t>(block_)].half_size.z();
  switch (phase_) {
    case Phase::approach: {
      // Grasp at the smallest equivalent yaw of the cube.
      yaw_ = quarter_turn_wrap(block_yaw(robot_.body(name).pose.orientation));
      std::vector<Eigen::Vector4d> path;
      if (tcp.z() > 0.25)
        path.push_back({kPark.x(), kPark.y(), kPark.z(), 0.0});  // from home
      else if (tcp.z() < kCruiseZ - 0.01)
        path.push_back({tcp.x(), tcp.y(), kCruiseZ, yaw_});
      path.push_back({b.x(), b.y(), kCruiseZ, yaw_});
      phase_ = Phase::open;
      return move(path, "above the " + name + ", gripper aligned with its faces");
    }
    case Phase::open:
      if ((tcp.head<2>() - b.head<2>()).norm() > 0.01 && ++retries_ <= 3) {
        phase_ = Phase::approach;
        return next_reply();
      }
      phase_ = Phase::descend;
      return gripper(kPregrasp, "open before descending onto the " + name);
    case Phase::descend:
      phase_ = Phase::close;
      return move({{b.x(), b.y(), half + kGraspClearance, yaw_}}, "descend around the " + name);
    case Phase::close:
      phase_ = Phase::transport;
      return gripper(0.0, "close on the " + name);
    case Phase::transport: {
      const double held = robot_.measure()[static_cast<size_t>(arm_)].gripper_normalized;
      if (held < 0.2) {  // closed on nothing: try again from above
        if (++retries_ > 3) {
          block_ = -1;
          return next_reply();
        }
        phase_ = Phase::approach;
        return gripper(kPregrasp, "missed the " + name + "; open and retry");
      }
      const Eigen::Vector3d t = target_in_base(block_, arm_);
      const double target_yaw = task_.blocks()[static_cast<size_t>(block_)].target->z();
      phase_ = Phase::release;
      const double grasp_yaw = yaw_;
      yaw_ = target_yaw;
      return move({{b.x(), b.y(), kCruiseZ, grasp_yaw},
                   {t.x(), t.y(), kCruiseZ, target_yaw},
                   {t.x(), t.y(), half + kGraspClearance + kPlaceDrop, target_yaw}},
                  "carry the " + name + " to its slot and lower it");
    }
    case Phase::release:
      phase_ = Phase::retreat;
      return gripper(kRelease, "the " + name + " rests on the table; release");
    case Phase::retreat: {
      block_ = -1;
      // Park over the arm's own side so the other arm has the middle of the table.
      return move({{tcp.x(), tcp.y(), kCruiseZ, yaw_}, {kPark.x(), kPark.y(), kPark.z(), 0.0}},
                  "lift clear of the " + name + " and park");
    }
  }
  return done();
}

}  // namespace gptpolicy::sim
