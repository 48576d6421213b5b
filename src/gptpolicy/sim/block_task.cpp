#include "gptpolicy/sim/block_task.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/oracle.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

std::string vec(const Eigen::VectorXd& v) {
  std::ostringstream ss;
  ss.precision(9);
  for (Eigen::Index i = 0; i < v.size(); ++i) ss << (i ? " " : "") << v[i];
  return ss.str();
}

}  // namespace

BlockArrangementTask::BlockArrangementTask(const json& spec, TaskInfo info)
    : Task(std::move(info), false) {
  TaskSpecReader r;
  try {
    const json& blocks = r.member(spec, "", "blocks");
    if (!blocks.is_array()) throw std::runtime_error("is not an array");
    for (size_t i = 0; i < blocks.size(); ++i) {
      const json& b = blocks[i];
      const std::string where = "blocks[" + std::to_string(i) + "].";
      BlockSpec s;
      s.name = r.text(b, where, "name");
      s.half_size = r.numbers(b, where, "half_size", 3);
      s.rgba = r.numbers(b, where, "rgba", 4);
      s.mass = r.positive_or(b, where, "mass", 0.05);
      if (b.contains("target")) s.target = r.numbers(b, where, "target", 3);
      if (b.contains("start")) s.start = r.object(b, where, "start");
      for (const char* key : {"x", "y"})
        if (s.start.contains(key)) r.range(s.start, where + "start.", key);
      blocks_.push_back(s);
    }
    placement_ = r.object(spec, "", "placement");
    for (const char* key : {"x", "y", "yaw"})
      if (placement_.contains(key)) r.range(placement_, "placement.", key);
    r.number_or(placement_, "placement.", "min_separation_m", 0.0);
    // reset() draws from these: each block needs x and y (its own or the placement's), and yaw.
    for (size_t i = 0; i < blocks_.size(); ++i)
      for (const char* key : {"x", "y"})
        if (!blocks_[i].start.contains(key) && !placement_.contains(key)) {
          r.field = "blocks[" + std::to_string(i) + "].start." + key;
          throw std::runtime_error("is missing (and placement has none)");
        }
    r.member(placement_, "placement.", "yaw");
    if (spec.contains("success")) {
      const json& rule_spec = r.object(spec, "", "success");
      SuccessRule rule;
      for (auto [key, value] : {std::pair{"position_tolerance_m", &rule.position_tolerance_m},
                                {"yaw_tolerance_rad", &rule.yaw_tolerance_rad},
                                {"rest_height_tolerance_m", &rule.rest_height_tolerance_m},
                                {"gripper_open_min", &rule.gripper_open_min}})
        *value = r.number_or(rule_spec, "success.", key, *value);
      success_ = rule;
      for (size_t i = 0; i < blocks_.size(); ++i)
        if (!blocks_[i].target) {
          r.field = "blocks[" + std::to_string(i) + "].target";
          throw std::runtime_error("is missing (a task with a success rule needs every target)");
        }
    }
  } catch (const std::exception& e) {
    r.fail(e);
  }
  has_oracle_ = success_.has_value();
}

std::string BlockArrangementTask::objects_xml() const {
  std::string xml;
  for (const auto& b : blocks_)
    xml += "<body name=\"" + b.name + "\" pos=\"0.3 0 " + std::to_string(b.half_size.z()) +
           "\"><freejoint name=\"" + b.name + "\"/><geom name=\"" + b.name +
           "\" type=\"box\" size=\"" + vec(b.half_size) + "\" rgba=\"" + vec(b.rgba) +
           "\" mass=\"" + std::to_string(b.mass) +
           "\" friction=\"1 0.01 0.001\" condim=\"4\"/></body>\n";
  return xml;
}

void BlockArrangementTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  std::mt19937 rng(seed);
  const auto range = [&](const json& region, const char* key) {
    const auto r = (region.is_object() && region.contains(key) ? region : placement_)
                       .at(key)
                       .get<std::vector<double>>();
    return std::uniform_real_distribution<double>(r.at(0), r.at(1));
  };
  auto uyaw = range(placement_, "yaw");
  const double sep = placement_.value("min_separation_m", 0.06);
  std::vector<Eigen::Vector2d> placed;
  for (const auto& b : blocks_) {
    auto ux = range(b.start, "x"), uy = range(b.start, "y");
    Eigen::Vector2d xy;
    int tries = 0;
    do {
      xy = {ux(rng), uy(rng)};
      if (++tries > 10000)
        throw std::runtime_error("task " + info_.id + ": cannot place " + b.name);
    } while (std::any_of(placed.begin(), placed.end(),
                         [&](const Eigen::Vector2d& p) { return (p - xy).norm() < sep; }));
    placed.push_back(xy);
    geometry::Pose pose;
    pose.position = {xy.x(), xy.y(), b.half_size.z() + 1e-4};
    pose.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
  }
  robot.hold(0.2);  // let the blocks rest on the table
}

TaskCheck BlockArrangementTask::check(SimRobot& robot) const {
  TaskCheck c;
  if (!success_) return c;
  c.has_criterion = true;
  c.success = true;
  json blocks = json::object();
  int in_place = 0;
  for (const auto& b : blocks_) {
    const auto truth = robot.body(b.name);
    const Eigen::Vector3d& p = truth.pose.position;
    const double err = (p.head<2>() - b.target->head<2>()).norm();
    const double yaw_err =
        std::abs(quarter_turn_wrap(block_yaw(truth.pose.orientation) - b.target->z()));
    // Upright: the block's z axis stays vertical.
    const double tilt =
        std::acos(std::clamp((truth.pose.orientation * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
    const double tilt_err = std::min(tilt, std::abs(M_PI / 2 - tilt));
    const bool resting = std::abs(p.z() - b.half_size.z()) <= success_->rest_height_tolerance_m;
    bool touched = false;
    for (const auto& other : robot.contacts_of(b.name))
      touched = touched || other.rfind("left_", 0) == 0 || other.rfind("right_", 0) == 0;
    const bool ok = err <= success_->position_tolerance_m &&
                    yaw_err <= success_->yaw_tolerance_rad && resting && !touched && tilt_err < 0.2;
    c.success = c.success && ok;
    in_place += ok;
    blocks[b.name] = {{"position_error_m", err},
                      {"yaw_error_rad", yaw_err},
                      {"resting", resting},
                      {"touched_by_robot", touched},
                      {"ok", ok}};
  }
  json grippers = json::object();
  for (const auto& m : robot.measure()) {
    const bool open = m.gripper_normalized >= success_->gripper_open_min;
    c.success = c.success && open;
    grippers[m.arm] = {{"normalized", m.gripper_normalized}, {"open", open}};
  }
  c.details = {{"blocks", blocks}, {"grippers", grippers}};
  // Progress: the share of blocks in place; 1 only with the grippers open too.
  c.progress = c.success
                   ? 1.0
                   : std::min(static_cast<double>(in_place) / std::max<size_t>(1, blocks_.size()),
                              1.0 - 1e-9);
  return c;
}

perception::Image BlockArrangementTask::render_goal(const robot::RobotProfile& profile,
                                                    std::uint32_t /*seed*/, int width,
                                                    int height) const {
  SimOptions options;
  options.image_width = width;
  options.image_height = height;
  SimRobot robot(profile, objects_xml(), options);
  for (const auto& b : blocks_) {
    if (!b.target) continue;
    geometry::Pose pose;
    pose.position = {b.target->x(), b.target->y(), b.half_size.z()};
    pose.orientation =
        Eigen::Quaterniond(Eigen::AngleAxisd(b.target->z(), Eigen::Vector3d::UnitZ()));
    robot.set_body_pose(b.name, pose);
  }
  for (const auto& f : robot.capture())
    if (f.camera == "top") return f.image;
  throw std::runtime_error("task " + info_.id + ": the scene has no top camera");
}

std::unique_ptr<Oracle> BlockArrangementTask::make_oracle(SimRobot& robot) const {
  if (!success_) return nullptr;
  return std::make_unique<PickPlaceOracle>(*this, robot);
}

std::vector<std::string> BlockArrangementTask::human_graspable() const {
  std::vector<std::string> names;
  if (success_)
    for (const auto& b : blocks_) names.push_back(b.name);
  return names;
}

HumanScript BlockArrangementTask::human_script(SimRobot& robot, std::uint32_t /*seed*/) const {
  if (!success_) return Task::human_script(robot, 0);
  constexpr double kCarryHeight_m = 0.13;  // above every block on the table
  constexpr double kSpeed_mps = 0.4;       // an unhurried hand
  // The fingers' heading nearest the hand's rest heading that is square to the block.
  const auto heading = [](double block_yaw) {
    const double rest = human_rest_pose().yaw;
    return rest - quarter_turn_wrap(rest - block_yaw);
  };
  HumanScript script;
  Eigen::Vector3d at = human_rest_pose().position;
  const auto key = [&](const Eigen::Vector3d& p, double yaw, double min_s, std::string note) {
    HandKeyframe k;
    k.position = p;
    k.yaw = yaw;
    k.duration_s = std::max(min_s, (p - at).norm() / kSpeed_mps);
    k.note = std::move(note);
    at = p;
    script.keyframes.push_back(k);
    return script.keyframes.size() - 1;
  };
  for (const auto& b : blocks_) {
    const auto truth = robot.body(b.name);
    const Eigen::Vector3d start = truth.pose.position;
    const double pick_yaw = heading(block_yaw(truth.pose.orientation));
    const double place_yaw = heading(b.target->z());
    const std::string colour = b.name.substr(0, b.name.find('_'));
    key({start.x(), start.y(), kCarryHeight_m}, pick_yaw, 0.8,
        "reach over the " + colour + " block");
    script.keyframes[key(start, pick_yaw, 0.6, "grasp the " + colour + " block")].grasp = b.name;
    key({start.x(), start.y(), kCarryHeight_m}, pick_yaw, 0.5, "lift the " + colour + " block");
    key({b.target->x(), b.target->y(), kCarryHeight_m}, place_yaw, 0.8,
        "carry the " + colour + " block to its slot");
    // 1 mm above the rest height: the block drops onto the table when released.
    const Eigen::Vector3d slot(b.target->x(), b.target->y(), b.half_size.z() + 0.001);
    script.keyframes[key(slot, place_yaw, 0.6, "place the " + colour + " block")].release = true;
    key({slot.x(), slot.y(), kCarryHeight_m}, place_yaw, 0.4, "");
  }
  script.hold_end_s = 1.0;
  return script;
}

}  // namespace gptpolicy::sim
