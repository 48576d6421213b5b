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

BlockPickPlace::BlockPickPlace(SimRobot& robot, std::string body, double half_height_m, int arm,
                               const Eigen::Vector3d& target)
    : robot_(robot), body_(std::move(body)), half_(half_height_m), arm_(arm), target_(target) {}

Eigen::Vector3d BlockPickPlace::in_base(const Eigen::Vector3d& world) const {
  return robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world.inverse().transform(world);
}

std::string BlockPickPlace::move(const std::vector<Eigen::Vector4d>& poses,
                                 const std::string& note) const {
  return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
}

std::string BlockPickPlace::gripper(double opening, const std::string& note) const {
  return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
}

std::optional<std::string> BlockPickPlace::next() {
  if (phase_ == Phase::over) return std::nullopt;
  const auto& name = body_;
  const auto tcp = robot_.measure()[static_cast<size_t>(arm_)].tcp.position;
  const Eigen::Vector3d b = in_base(robot_.body(name).pose.position);
  const double half = half_;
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
        return next();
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
          gave_up_ = true;
          phase_ = Phase::over;
          return std::nullopt;
        }
        phase_ = Phase::approach;
        return gripper(kPregrasp, "missed the " + name + "; open and retry");
      }
      const Eigen::Vector3d t = in_base({target_.x(), target_.y(), half});
      const double target_yaw = target_.z();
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
    case Phase::retreat:
      phase_ = Phase::over;
      // Park over the arm's own side so the other arm has the middle of the table.
      return move({{tcp.x(), tcp.y(), kCruiseZ, yaw_}, {kPark.x(), kPark.y(), kPark.z(), 0.0}},
                  "lift clear of the " + name + " and park");
    case Phase::over:
      break;
  }
  return std::nullopt;
}

PickPlaceOracle::PickPlaceOracle(const BlockArrangementTask& task, SimRobot& robot)
    : task_(task), robot_(robot), attempts_(task.blocks().size(), 0) {}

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
    const auto& b = task_.blocks()[i];
    const auto pos = robot_.body(b.name).pose.position;
    int arm = pos.y() >= 0.0 ? 0 : 1;  // the arm on the block's side
    if (robot_.profile().arms.size() < 2) arm = 0;
    current_.emplace(robot_, b.name, b.half_size.z(), arm, *b.target);
    return true;
  }
  return false;
}

std::string PickPlaceOracle::next_reply() {
  for (;;) {
    if (!current_ && !pick_next_block())
      return done_call("every block is at its place in the target layout",
                       "picked each block with the arm on its side");
    if (auto call = current_->next()) return *call;
    current_.reset();
  }
}

}  // namespace gptpolicy::sim
