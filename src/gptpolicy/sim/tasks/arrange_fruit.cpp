#include "gptpolicy/sim/tasks/arrange_fruit.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"
#include "gptpolicy/sim/task_support.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

//! The task mark that keeps the episode's seed (the goal layout is a function of it).
constexpr const char* kSeedMark = "arrange_fruit.seed";

constexpr double kCruiseZ =
    0.08;  //!< TCP height for transport: fingers clear every fruit, reach 0.47 m
constexpr double kPlaceDrop = 0.004;     //!< released this far above the grasp height
constexpr double kPregrasp = 0.8;        //!< opening before a grasp and at release
constexpr double kHeldMin = 0.15;        //!< a closed gripper above this holds a fruit
constexpr double kInPlaceM = 0.01;       //!< the oracle leaves a fruit this close to its goal
constexpr double kPadClearance = 0.003;  //!< finger pads above the table at the grasp
//! Tool-down pose in an arm's base frame, reachable from home, off the table's middle.
const Eigen::Vector3d kPark(0.3, 0.0, 0.15);

// n finite numbers (n = 0: any count >= 1).
std::vector<double> finite_numbers(const json& j, std::size_t n) {
  const Eigen::VectorXd v = TaskSpecReader::numbers_in(j, n);
  return {v.data(), v.data() + v.size()};
}

Eigen::Vector2d range_of(const json& j) {
  const auto r = finite_numbers(j, 2);
  if (r[0] > r[1]) throw std::runtime_error("must be [low, high] with low <= high");
  return {r[0], r[1]};
}

// The horizontal reach of a primitive from the body origin.
double footprint(const FruitGeom& g) {
  if (g.type == "capsule" && !g.fromto.empty())
    return std::max(std::hypot(g.fromto[0], g.fromto[1]), std::hypot(g.fromto[3], g.fromto[4])) +
           g.size[0];
  const double at = g.pos.head<2>().norm();
  if (g.type == "box") return at + std::hypot(g.size[0], g.size[1]);
  if (g.type == "ellipsoid") return at + std::max(g.size[0], g.size[1]);
  return at + g.size[0];  // sphere, cylinder, capsule along z
}

std::size_t size_count(const std::string& type) {
  if (type == "sphere") return 1;
  if (type == "capsule" || type == "cylinder") return 2;
  if (type == "ellipsoid" || type == "box") return 3;
  throw std::runtime_error("is not one of sphere, ellipsoid, capsule, box, cylinder");
}

// yaw in [-pi, pi).
double wrap_pi(double a) { return a - 2 * M_PI * std::floor((a + M_PI) / (2 * M_PI)); }
}  // namespace

LayoutMatch match_layout(const std::vector<Eigen::Vector2d>& current,
                         const std::vector<Eigen::Vector2d>& goal, const std::vector<bool>& resting,
                         const FruitRule& rule) {
  LayoutMatch m;
  const std::size_t n = goal.size();
  if (current.size() != n || resting.size() != n)
    throw std::invalid_argument("match_layout: layouts of different sizes");
  if (n == 0) return m;
  std::vector<Eigen::Vector2d> d(n);
  for (std::size_t i = 0; i < n; ++i) d[i] = current[i] - goal[i];
  for (const auto& x : d) m.shift += x / static_cast<double>(n);
  m.success = m.shift.norm() <= rule.shift_tolerance_m;
  for (std::size_t i = 0; i < n; ++i) {
    m.residual_m.push_back((d[i] - m.shift).norm());
    m.success = m.success && resting[i] && m.residual_m.back() <= rule.relative_tolerance_m;
  }
  // The largest group that fits one shift: the shift of each resting fruit, and the centroids'.
  std::vector<Eigen::Vector2d> shifts = {m.shift};
  for (std::size_t j = 0; j < n; ++j)
    if (resting[j]) shifts.push_back(d[j]);
  for (const auto& t : shifts) {
    if (t.norm() > rule.shift_tolerance_m) continue;
    int group = 0;
    for (std::size_t i = 0; i < n; ++i)
      group += resting[i] && (d[i] - t).norm() <= rule.relative_tolerance_m;
    m.best_group = std::max(m.best_group, group);
  }
  if (m.best_group < rule.min_group) m.best_group = 0;
  m.progress = m.success ? 1.0 : std::min(m.best_group / static_cast<double>(n), 1.0 - 1e-9);
  return m;
}

std::vector<FruitSpec> read_fruits(TaskSpecReader& r, const json& fruits, const std::string& path) {
  r.field = path;
  std::vector<FruitSpec> out;
  if (!fruits.is_array() || fruits.empty()) throw std::runtime_error("is not a non-empty array");
  for (std::size_t i = 0; i < fruits.size(); ++i) {
    const std::string where = path + "[" + std::to_string(i) + "].";
    FruitSpec f;
    const json& name = r.member(fruits[i], where, "name");
    if (!name.is_string() || name.get<std::string>().empty())
      throw std::runtime_error("is not a non-empty string");
    f.name = name.get<std::string>();
    for (const auto& other : out)
      if (other.name == f.name) throw std::runtime_error("repeats \"" + f.name + "\"");
    if (fruits[i].contains("grasp_height_m"))
      f.grasp_height_m = r.positive(fruits[i], where, "grasp_height_m");
    const json& geoms = r.member(fruits[i], where, "geoms");
    if (!geoms.is_array() || geoms.empty()) throw std::runtime_error("is not a non-empty array");
    for (std::size_t k = 0; k < geoms.size(); ++k) {
      const std::string gw = where + "geoms[" + std::to_string(k) + "].";
      FruitGeom g;
      const json& type = r.member(geoms[k], gw, "type");
      if (!type.is_string()) throw std::runtime_error("is not a string");
      g.type = type.get<std::string>();
      const std::size_t count = size_count(g.type);
      if (geoms[k].contains("fromto")) {
        g.fromto = finite_numbers(r.member(geoms[k], gw, "fromto"), 6);
        if (g.type != "capsule") throw std::runtime_error("is only for capsules");
      }
      g.size = finite_numbers(r.member(geoms[k], gw, "size"), g.fromto.empty() ? count : 1);
      for (double s : g.size)
        if (s <= 0.0) throw std::runtime_error("holds a size that is not positive");
      if (geoms[k].contains("pos")) {
        const auto p = finite_numbers(r.member(geoms[k], gw, "pos"), 3);
        g.pos = {p[0], p[1], p[2]};
      }
      if (geoms[k].contains("rgba")) {
        const auto c = finite_numbers(r.member(geoms[k], gw, "rgba"), 4);
        g.rgba = {c[0], c[1], c[2], c[3]};
      }
      if (geoms[k].contains("mass")) g.mass = r.positive(geoms[k], gw, "mass");
      if (geoms[k].contains("collide")) {
        const json& c = r.member(geoms[k], gw, "collide");
        if (!c.is_boolean()) throw std::runtime_error("is not true or false");
        g.collide = c.get<bool>();
      }
      f.footprint_m = std::max(f.footprint_m, footprint(g));
      f.geoms.push_back(std::move(g));
    }
    r.field = where + "geoms";
    if (std::none_of(f.geoms.begin(), f.geoms.end(), [](const FruitGeom& g) { return g.collide; }))
      throw std::runtime_error("has no geom that collides");
    out.push_back(std::move(f));
  }
  return out;
}

FruitArrangementTask::FruitArrangementTask(const json& spec, TaskInfo info)
    : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    fruits_ = read_fruits(r, r.member(spec, "", "fruits"), "fruits");
    const json& layout = r.member(spec, "", "layout");
    goal_x_ = range_of(r.member(r.member(layout, "layout.", "goal"), "layout.goal.", "x"));
    goal_y_ = range_of(r.member(layout["goal"], "layout.goal.", "y"));
    start_x_ = range_of(r.member(r.member(layout, "layout.", "start"), "layout.start.", "x"));
    start_y_ = range_of(r.member(layout["start"], "layout.start.", "y"));
    yaw_ = range_of(r.member(layout, "layout.", "yaw"));
    if (layout.contains("clearance_m")) clearance_m_ = r.positive(layout, "layout.", "clearance_m");
    const json& bases =
        r.member(r.member(layout, "layout.", "workspace"), "layout.workspace.", "bases");
    if (!bases.is_array() || bases.empty()) throw std::runtime_error("is not a non-empty array");
    for (const auto& b : bases) {
      const auto v = finite_numbers(b, 2);
      bases_.emplace_back(v[0], v[1]);
    }
    reach_m_ = r.positive(layout["workspace"], "layout.workspace.", "reach_m");
    const json& rule = r.member(spec, "", "success");
    for (auto [key, value] : {std::pair{"relative_tolerance_m", &rule_.relative_tolerance_m},
                              {"shift_tolerance_m", &rule_.shift_tolerance_m},
                              {"rest_height_tolerance_m", &rule_.rest_height_tolerance_m},
                              {"tilt_tolerance_rad", &rule_.tilt_tolerance_rad}})
      if (rule.is_object() && rule.contains(key)) *value = r.positive(rule, "success.", key);
    if (rule.is_object() && rule.contains("min_group")) {
      const json& g = r.member(rule, "success.", "min_group");
      if (!g.is_number_integer() || g.get<long long>() < 1 ||
          g.get<long long>() > static_cast<long long>(fruits_.size()))
        throw std::runtime_error("is not a whole number from 1 to the number of fruits");
      rule_.min_group = g.get<int>();
    }
    r.field = "success";
    if (!rule.is_object()) throw std::runtime_error("is not an object");
  } catch (const std::exception& e) {
    r.fail(e);
  }
  // A spec whose regions cannot hold the layouts is broken: find out now, not at an episode.
  try {
    start_layout(0);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("task: field \"layout\": " + std::string(e.what()));
  }
}

namespace {

// Goal and start of one seed, drawn together: a goal whose start cannot be placed is redrawn.
struct Layouts {
  FruitLayout goal, start;
};

// Both layouts come from one generator so the goal image and the check can never disagree.
Layouts draw_layouts(const std::vector<FruitSpec>& fruits, const Eigen::Vector2d& gx,
                     const Eigen::Vector2d& gy, const Eigen::Vector2d& sx,
                     const Eigen::Vector2d& sy, const Eigen::Vector2d& yaw, double clearance,
                     const std::vector<Eigen::Vector2d>& bases, double reach, const FruitRule& rule,
                     std::uint32_t seed) {
  std::seed_seq seq{seed, 0x66727569u};  // "frui": this task's own stream
  std::mt19937 rng(seq);
  std::uniform_real_distribution<double> ugx(gx[0], gx[1]), ugy(gy[0], gy[1]);
  std::uniform_real_distribution<double> usx(sx[0], sx[1]), usy(sy[0], sy[1]);
  std::uniform_real_distribution<double> uyaw(yaw[0], yaw[1]);
  const std::size_t n = fruits.size();
  const auto apart = [&](const FruitLayout& placed, std::size_t i, const Eigen::Vector2d& xy) {
    for (std::size_t k = 0; k < placed.size(); ++k)
      if ((placed[k].head<2>() - xy).norm() <
          fruits[i].footprint_m + fruits[k].footprint_m + clearance)
        return false;
    return true;
  };
  // One arm base must reach both places of a fruit: no handover between the arms.
  const auto reachable = [&](const Eigen::Vector2d& xy, const Eigen::Vector2d* goal) {
    for (const auto& b : bases)
      if ((xy - b).norm() <= reach && (!goal || (*goal - b).norm() <= reach)) return true;
    return false;
  };
  // Places fruits one by one, each within 200 draws; false when one does not fit.
  const auto fill = [&](FruitLayout& out, auto& ux, auto& uy, const FruitLayout* avoid) {
    out.clear();
    for (std::size_t i = 0; i < n; ++i) {
      bool placed = false;
      for (int t = 0; t < 200 && !placed; ++t) {
        const Eigen::Vector2d xy(ux(rng), uy(rng));
        const Eigen::Vector2d own_goal = avoid ? avoid->at(i).head<2>() : Eigen::Vector2d();
        if (!apart(out, i, xy) || !reachable(xy, avoid ? &own_goal : nullptr)) continue;
        if (avoid) {  // clear of every goal place
          bool clear = true;
          for (std::size_t k = 0; k < n && clear; ++k)
            clear = (avoid->at(k).head<2>() - xy).norm() >=
                    fruits[i].footprint_m + fruits[k].footprint_m + clearance;
          if (!clear) continue;
        }
        out.push_back({xy.x(), xy.y(), uyaw(rng)});
        placed = true;
      }
      if (!placed) return false;
    }
    return true;
  };
  Layouts l;
  for (int attempt = 0; attempt < 500; ++attempt) {
    if (!fill(l.goal, ugx, ugy, nullptr)) continue;
    for (int s = 0; s < 20; ++s) {
      if (!fill(l.start, usx, usy, &l.goal)) continue;
      std::vector<Eigen::Vector2d> a, b;
      for (std::size_t i = 0; i < n; ++i) {
        a.push_back(l.start[i].head<2>());
        b.push_back(l.goal[i].head<2>());
      }
      // No group of fruits may start in its goal arrangement.
      if (match_layout(a, b, std::vector<bool>(n, true), rule).best_group == 0) return l;
    }
  }
  throw std::runtime_error(
      "the regions cannot hold a goal and a start layout of the fruits (seed " +
      std::to_string(seed) + ")");
}

}  // namespace

FruitLayout FruitArrangementTask::goal_layout(std::uint32_t seed) const {
  return draw_layouts(fruits_, goal_x_, goal_y_, start_x_, start_y_, yaw_, clearance_m_, bases_,
                      reach_m_, rule_, seed)
      .goal;
}

FruitLayout FruitArrangementTask::start_layout(std::uint32_t seed) const {
  return draw_layouts(fruits_, goal_x_, goal_y_, start_x_, start_y_, yaw_, clearance_m_, bases_,
                      reach_m_, rule_, seed)
      .start;
}

std::uint32_t FruitArrangementTask::seed_of(const SimRobot& robot) {
  const auto it = robot.task_marks().find(kSeedMark);
  if (it == robot.task_marks().end())
    throw std::logic_error("arrange_fruit: the scene was not reset by this task (no seed)");
  return static_cast<std::uint32_t>(it->second);
}

std::string fruit_bodies_xml(const std::vector<FruitSpec>& fruits) {
  std::string xml;
  for (const auto& f : fruits) {
    xml += "<body name=\"" + f.name + "\" pos=\"0.3 0 0\"><freejoint name=\"" + f.name + "\"/>";
    for (std::size_t k = 0; k < f.geoms.size(); ++k) {
      const auto& g = f.geoms[k];
      xml += "<geom name=\"" + f.name + "_" + std::to_string(k) + "\" type=\"" + g.type +
             "\" size=\"" + numbers(g.size.data(), g.size.size()) + "\"";
      if (!g.fromto.empty())
        xml += " fromto=\"" + numbers(g.fromto.data(), 6) + "\"";
      else
        xml += " pos=\"" + numbers(g.pos.data(), 3) + "\"";
      xml += " rgba=\"" + numbers(g.rgba.data(), 4) + "\" mass=\"" + numbers(&g.mass, 1) + "\"";
      // Torsional friction (condim 4) keeps a fruit from spinning away on its base.
      xml += g.collide ? " friction=\"1 0.01 0.001\" condim=\"4\""
                       : " contype=\"0\" conaffinity=\"0\"";
      xml += "/>";
    }
    xml += "</body>\n";
  }
  return xml;
}

std::string FruitArrangementTask::objects_xml() const { return fruit_bodies_xml(fruits_); }

void FruitArrangementTask::place(SimRobot& robot, const FruitLayout& layout) const {
  for (std::size_t i = 0; i < fruits_.size(); ++i) {
    geometry::Pose pose;
    pose.position = {layout.at(i).x(), layout.at(i).y(), 1e-4};
    pose.orientation = yaw_quat(layout.at(i).z());
    robot.set_body_pose(fruits_[i].name, pose);
  }
}

void FruitArrangementTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  robot.task_marks()[kSeedMark] = static_cast<double>(seed);
  place(robot, start_layout(seed));
  robot.hold(0.3);  // let the fruits settle on the table
}

TaskCheck FruitArrangementTask::check(SimRobot& robot) const {
  const FruitLayout goal = goal_layout(seed_of(robot));
  TaskCheck c;
  c.has_criterion = true;
  std::vector<Eigen::Vector2d> now, want;
  std::vector<bool> resting;
  json fruits = json::object();
  for (std::size_t i = 0; i < fruits_.size(); ++i) {
    const auto truth = robot.body(fruits_[i].name);
    const Eigen::Vector3d& p = truth.pose.position;
    const double up = (truth.pose.orientation * Eigen::Vector3d::UnitZ()).z();
    const double tilt = std::acos(std::clamp(up, -1.0, 1.0));
    bool touched = false;
    for (const auto& other : robot.contacts_of(fruits_[i].name))
      for (const auto& arm : robot.arm_names()) touched = touched || other.rfind(arm + "_", 0) == 0;
    const bool on_table = std::abs(p.z()) <= rule_.rest_height_tolerance_m;
    const bool upright = tilt <= rule_.tilt_tolerance_rad;
    now.push_back(p.head<2>());
    want.push_back(goal[i].head<2>());
    resting.push_back(on_table && upright && !touched);
    fruits[fruits_[i].name] = {{"position_m", {p.x(), p.y(), p.z()}},
                               {"goal_m", {goal[i].x(), goal[i].y()}},
                               {"height_m", p.z()},
                               {"tilt_rad", tilt},
                               {"touched_by_robot", touched},
                               {"resting", resting.back()}};
  }
  const LayoutMatch m = match_layout(now, want, resting, rule_);
  for (std::size_t i = 0; i < fruits_.size(); ++i) {
    auto& f = fruits[fruits_[i].name];
    f["relative_error_m"] = m.residual_m[i];
    f["ok"] = resting[i] && m.residual_m[i] <= rule_.relative_tolerance_m;
  }
  c.success = m.success;
  c.progress = m.progress;
  c.details = {{"fruits", fruits},
               {"layout_shift_m", m.shift.norm()},
               {"best_group", m.best_group},
               {"seed", seed_of(robot)}};
  return c;
}

perception::Image FruitArrangementTask::render_goal(const robot::RobotProfile& profile,
                                                    std::uint32_t seed, int width,
                                                    int height) const {
  SimOptions options;
  options.image_width = width;
  options.image_height = height;
  SimRobot robot(profile, objects_xml(), options);
  place(robot, goal_layout(seed));
  for (const auto& f : robot.capture())
    if (f.camera == "top") return f.image;
  throw std::runtime_error("task " + info_.id + ": the scene has no top camera");
}

std::unique_ptr<Oracle> FruitArrangementTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<FruitPickPlaceOracle>(*this, robot);
}

std::unique_ptr<Task> make_arrange_fruit(const json& spec, TaskInfo info) {
  return std::make_unique<FruitArrangementTask>(spec, std::move(info));
}

// ---- the scripted oracle ----

FruitPickPlaceOracle::FruitPickPlaceOracle(const FruitArrangementTask& task, SimRobot& robot)
    : task_(task),
      robot_(robot),
      goal_(task.goal_layout(FruitArrangementTask::seed_of(robot))),
      attempts_(task.fruits().size(), 0) {
  for (const auto& arm : robot.arm_names())
    pad_below_tcp_.push_back(pad_reach_below_tcp(robot, arm));
}

double FruitPickPlaceOracle::grasp_z(int fruit) const {
  // The pads close at the fruit's widest section unless they would then touch the table.
  return std::max(task_.fruits()[static_cast<std::size_t>(fruit)].grasp_height_m,
                  pad_below_tcp_[static_cast<std::size_t>(arm_)] + kPadClearance);
}

Eigen::Vector3d FruitPickPlaceOracle::in_base(const Eigen::Vector3d& world) const {
  return robot_.profile().arms[static_cast<std::size_t>(arm_)].base_in_world.inverse().transform(
      world);
}

bool FruitPickPlaceOracle::in_place(int fruit) const {
  const auto i = static_cast<std::size_t>(fruit);
  const auto p = robot_.body(task_.fruits()[i].name).pose.position;
  return (p.head<2>() - goal_[i].head<2>()).norm() < kInPlaceM && std::abs(p.z()) < 0.004;
}

bool FruitPickPlaceOracle::pick_next_fruit() {
  for (std::size_t i = 0; i < task_.fruits().size(); ++i) {
    if (in_place(static_cast<int>(i)) || attempts_[i] >= 3) continue;
    ++attempts_[i];
    fruit_ = static_cast<int>(i);
    // The arm whose base is nearer the farther of start and goal (the generator made one reach
    // both); a repeated attempt takes the other arm.
    const auto pos = robot_.body(task_.fruits()[i].name).pose.position;
    const std::size_t arms = robot_.profile().arms.size();
    std::vector<double> reach(arms);
    for (std::size_t a = 0; a < arms; ++a) {
      const Eigen::Vector2d base = robot_.profile().arms[a].base_in_world.position.head<2>();
      reach[a] = std::max((pos.head<2>() - base).norm(), (goal_[i].head<2>() - base).norm());
    }
    std::vector<std::size_t> order(arms);
    for (std::size_t a = 0; a < arms; ++a) order[a] = a;
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t x, std::size_t y) { return reach[x] < reach[y]; });
    arm_ = static_cast<int>(order[static_cast<std::size_t>(attempts_[i] - 1) % arms]);
    plain_carry_ = false;
    phase_ = Phase::approach;
    retries_ = 0;
    return true;
  }
  return false;
}

std::string FruitPickPlaceOracle::move(const std::vector<Eigen::Vector4d>& poses,
                                       const std::string& note) const {
  return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
}

std::string FruitPickPlaceOracle::gripper(double opening, const std::string& note) const {
  return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
}

std::string FruitPickPlaceOracle::done() const {
  return done_call("every fruit is at its place in the layout of the reference image",
                   "picked each fruit across its narrow side with the arm on its side");
}

std::string FruitPickPlaceOracle::next_reply() {
  if (fruit_ < 0 && !pick_next_fruit()) return done();
  const auto i = static_cast<std::size_t>(fruit_);
  const auto& spec = task_.fruits()[i];
  const auto& name = spec.name;
  const auto tcp = robot_.measure()[static_cast<std::size_t>(arm_)].tcp.position;
  const auto truth = robot_.body(name);
  const double base_yaw =
      block_yaw(robot_.profile().arms[static_cast<std::size_t>(arm_)].base_in_world.orientation);
  const double fruit_yaw = block_yaw(truth.pose.orientation);
  const Eigen::Vector3d f =
      in_base({truth.pose.position.x(), truth.pose.position.y(), grasp_z(fruit_)});
  switch (phase_) {
    case Phase::approach: {
      // Close across the fruit's narrow side (its body y), at the equivalent yaw nearest the
      // arm's azimuth (where the wrist has the most room either way).
      const double az = std::atan2(f.y(), f.x());
      yaw_ = grasp_yaw_ = az + wrap_half(fruit_yaw - base_yaw - az);
      std::vector<Eigen::Vector4d> path;
      if (tcp.z() > 0.25)
        path.push_back({kPark.x(), kPark.y(), kPark.z(), 0.0});  // from home
      else if (tcp.z() < kCruiseZ - 0.01)
        path.push_back({tcp.x(), tcp.y(), kCruiseZ, yaw_});
      path.push_back({f.x(), f.y(), kCruiseZ, yaw_});
      phase_ = Phase::open;
      return move(path, "above the " + name + ", fingers across it");
    }
    case Phase::open:
      if ((tcp.head<2>() - f.head<2>()).norm() > 0.01 && ++retries_ <= 3) {
        phase_ = Phase::approach;
        return next_reply();
      }
      phase_ = Phase::descend;
      return gripper(kPregrasp, "open before descending onto the " + name);
    case Phase::descend:
      phase_ = Phase::close;
      return move({{f.x(), f.y(), f.z(), yaw_}}, "descend around the " + name);
    case Phase::close:
      phase_ = Phase::transport;
      return gripper(0.0, "grasp the " + name);
    case Phase::transport: {
      const double held = robot_.measure()[static_cast<std::size_t>(arm_)].gripper_normalized;
      if (held < kHeldMin) {  // closed on nothing: try again from above
        if (++retries_ > 3) {
          fruit_ = -1;
          return next_reply();
        }
        phase_ = Phase::approach;
        return gripper(kPregrasp, "missed the " + name + "; open and retry");
      }
      const Eigen::Vector3d t = in_base({goal_[i].x(), goal_[i].y(), grasp_z(fruit_)});
      // Turn the fruit to its goal heading, modulo a half turn (orientation is not judged), at
      // the equivalent yaw nearest the goal's azimuth; after a refused carry, without turning.
      const double grasp_yaw = grasp_yaw_;
      const double az = std::atan2(t.y(), t.x());
      yaw_ = plain_carry_ ? grasp_yaw
                          : az + wrap_half(grasp_yaw + wrap_pi(goal_[i].z() - fruit_yaw) - az);
      phase_ = Phase::release;
      return move({{f.x(), f.y(), kCruiseZ, grasp_yaw},
                   {t.x(), t.y(), kCruiseZ, yaw_},
                   {t.x(), t.y(), t.z() + kPlaceDrop, yaw_}},
                  "carry the " + name + " to its place in the layout and lower it");
    }
    case Phase::release: {
      // A carry the planner refused leaves the fruit in the fingers away from its goal: carry
      // it again without turning it, else set it down here and let the next attempt retry.
      const Eigen::Vector3d t = in_base({goal_[i].x(), goal_[i].y(), grasp_z(fruit_)});
      if ((tcp.head<2>() - t.head<2>()).norm() > 0.015 && !plain_carry_) {
        plain_carry_ = true;
        phase_ = Phase::transport;
        return next_reply();
      }
      phase_ = Phase::retreat;
      return gripper(kPregrasp, "the " + name + " rests on the table; release");
    }
    case Phase::retreat: {
      fruit_ = -1;
      // Park over the arm's own side so the other arm has the middle of the table.
      return move({{tcp.x(), tcp.y(), kCruiseZ, yaw_}, {kPark.x(), kPark.y(), kPark.z(), 0.0}},
                  "lift clear of the " + name + " and park");
    }
  }
  return done();
}

}  // namespace gptpolicy::sim::tasks
