#include "gptpolicy/sim/tasks/pointed_fruit_pickup.hpp"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"
#include "gptpolicy/sim/task_support.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

//! The task marks: the episode's seed, and what the monitor saw of the OK sign.
constexpr const char* kSeedMark = "pointed_fruit.seed";
constexpr const char* kOkMark = "pointed_fruit.ok_begun_s";
constexpr const char* kMotionMark = "pointed_fruit.motion_after_ok_m";
const std::string kOkTcpMark = "pointed_fruit.ok_tcp.";  // + arm index + ".x" / ".y" / ".z"

// The oracle's pick and place (arrange_fruit's approach; plate instead of a layout place).
constexpr double kCruiseZ = 0.08;        //!< TCP height for transport: fingers clear every fruit
constexpr double kPlaceDrop = 0.004;     //!< released this far above its rest on the plate
constexpr double kPregrasp = 0.8;        //!< opening before a grasp and at release
constexpr double kHeldMin = 0.15;        //!< a closed gripper above this holds a fruit
constexpr double kPadClearance = 0.003;  //!< finger pads above the table at the grasp
constexpr double kOracleReach = 0.42;    //!< tool-down reach from a base the oracle plans for
constexpr double kSlotStep = 0.01;       //!< the grid of places on the plate the oracle tries
//! Where an arm waits, tool down in its base frame: over its own side, above the fruits and the
//! hand's reach (arrange_fruit's park, reachable from home and from the table).
const Eigen::Vector3d kWithdrawn(0.3, 0.0, 0.15);

constexpr int kSenseEvery = 10;         //!< physics steps between the partner's looks at the arms
constexpr int kRetryEvery = 50;         //!< ... and between its tries for a clear path when blocked
constexpr double kPathStep_m = 0.02;    //!< the hand's path is checked at poses this far apart
constexpr double kGiveUpPause_s = 3.0;  //!< a point paused this long turns back
constexpr double kHandBeyondFruit_m = 0.12;  //!< how far past a fruit a viewer reads the finger
constexpr double kRayClearance_m = 0.03;     //!< other fruits this far from that line or more

// Distance in the plane from p to the segment a-b.
double segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-12), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

Eigen::Vector3d tcp_world(const SimRobot& robot, int site) {
  const mjData* d = const_cast<SimRobot&>(robot).data();
  return Eigen::Vector3d(d->site_xpos + 3 * site);
}

std::vector<int> tcp_sites(const SimRobot& robot) {
  std::vector<int> out;
  for (const auto& arm : robot.arm_names()) {
    const int s = mj_name2id(robot.model(), mjOBJ_SITE, (arm + "_tcp").c_str());
    if (s < 0)
      throw std::runtime_error("pointed_fruit_pickup: the scene has no site " + arm + "_tcp");
    out.push_back(s);
  }
  return out;
}

// The seeded scene: plate, fruit places and the pointing order, drawn in that order.
struct Draw {
  Eigen::Vector2d plate;
  FruitLayout fruits;
  std::vector<std::string> order;
};

Draw draw_scene(const PointedFruitSpec& s, std::uint32_t seed) {
  std::mt19937 rng(seed);
  const std::size_t n = s.fruits.size();
  for (int attempt = 0; attempt < 500; ++attempt) {
    Draw d;
    d.plate = {uniform(rng, s.plate_x), uniform(rng, s.plate_y)};
    bool ok = true;
    for (std::size_t i = 0; i < n && ok; ++i) {
      const double foot = s.fruits[i].footprint_m;
      bool placed = false;
      for (int tries = 0; tries < 200 && !placed; ++tries) {
        const Eigen::Vector2d p(uniform(rng, s.fruit_x), uniform(rng, s.fruit_y));
        if (std::min((p - s.base_left).norm(), (p - s.base_right).norm()) > s.reach_m) continue;
        if ((p - d.plate).norm() < s.plate_radius_m + foot + s.clearance_m) continue;
        bool clear = true;
        for (std::size_t j = 0; j < d.fruits.size(); ++j)
          clear = clear && (p - d.fruits[j].head<2>()).norm() >=
                               foot + s.fruits[j].footprint_m + s.clearance_m;
        if (!clear) continue;
        d.fruits.emplace_back(p.x(), p.y(), uniform(rng, {-M_PI, M_PI}));
        placed = true;
      }
      ok = placed;
    }
    if (!ok) continue;
    const int count =
        std::uniform_int_distribution<int>(s.partner.count[0], s.partner.count[1])(rng);
    std::vector<std::string> names;
    for (const auto& f : s.fruits) names.push_back(f.name);
    std::shuffle(names.begin(), names.end(), rng);
    names.resize(static_cast<std::size_t>(std::min<int>(count, static_cast<int>(n))));
    d.order = names;
    return d;
  }
  throw std::runtime_error(
      "pointed_fruit_pickup: the regions cannot hold the plate and the fruits (seed " +
      std::to_string(seed) + ")");
}

std::array<double, 2> range_or(TaskSpecReader& r, const json& obj, const std::string& path,
                               const char* key, std::array<double, 2> fallback) {
  return obj.is_object() && obj.contains(key) ? r.range(obj, path, key) : fallback;
}

}  // namespace

// ---- the task ----

PointedFruitTask::PointedFruitTask(const json& spec, TaskInfo info,
                                   std::vector<FruitSpec> borrowed_fruits)
    : Task(std::move(info), true) {
  TaskSpecReader r;
  auto& s = spec_;
  try {
    s.fruits = std::move(borrowed_fruits);
    if (spec.contains("more_fruits")) {
      for (auto& f : read_fruits(r, spec["more_fruits"], "more_fruits")) {
        for (const auto& other : s.fruits)
          if (other.name == f.name) throw std::runtime_error("repeats \"" + f.name + "\"");
        s.fruits.push_back(std::move(f));
      }
    }
    r.field = "fruits_from_task";
    if (s.fruits.size() < 2) throw std::runtime_error("the task has fewer than two fruits");
    const json& plate = r.object(spec, "", "plate");
    s.plate_radius_m = r.positive(plate, "plate.", "radius_m");
    s.plate_height_m = r.positive(plate, "plate.", "height_m");
    s.plate_mass_kg = r.positive_or(plate, "plate.", "mass_kg", s.plate_mass_kg);
    s.plate_friction = r.positive_or(plate, "plate.", "friction", s.plate_friction);
    if (plate.contains("rgba")) s.plate_rgba = r.numbers(plate, "plate.", "rgba", 4);
    const json& layout = r.object(spec, "", "layout");
    s.plate_x = r.range(r.object(layout, "layout.", "plate"), "layout.plate.", "x");
    s.plate_y = r.range(layout["plate"], "layout.plate.", "y");
    s.fruit_x = r.range(r.object(layout, "layout.", "fruits"), "layout.fruits.", "x");
    s.fruit_y = r.range(layout["fruits"], "layout.fruits.", "y");
    s.clearance_m = r.positive_or(layout, "layout.", "clearance_m", s.clearance_m);
    s.reach_m = r.positive_or(layout, "layout.", "reach_m", s.reach_m);
    const json& p = r.object(spec, "", "partner");
    auto& a = s.partner;
    const auto count = r.range(p, "partner.", "count");
    r.field = "partner.count";
    if (count[0] < 1 || count[1] > static_cast<double>(s.fruits.size()) ||
        count[0] != std::floor(count[0]) || count[1] != std::floor(count[1]))
      throw std::runtime_error("must be whole numbers from 1 to the number of fruits");
    a.count = {static_cast<int>(count[0]), static_cast<int>(count[1])};
    a.reaction_s = range_or(r, p, "partner.", "reaction_s", a.reaction_s);
    a.move_s = range_or(r, p, "partner.", "move_s", a.move_s);
    a.point_hold_s = range_or(r, p, "partner.", "point_hold_s", a.point_hold_s);
    a.ok_hold_s = range_or(r, p, "partner.", "ok_hold_s", a.ok_hold_s);
    a.fingertip_distance_m =
        range_or(r, p, "partner.", "fingertip_distance_m", a.fingertip_distance_m);
    a.elevation_rad = range_or(r, p, "partner.", "elevation_rad", a.elevation_rad);
    for (const auto* range : {&a.reaction_s, &a.move_s, &a.point_hold_s, &a.ok_hold_s})
      if ((*range)[0] < 0.2 || (*range)[1] > 30) {
        r.field = "partner";
        throw std::runtime_error("its times must be in [0.2, 30] s");
      }
    if (p.contains("ok_position_m")) a.ok_position = r.numbers(p, "partner.", "ok_position_m", 3);
    a.arm_clearance_m = r.positive_or(p, "partner.", "arm_clearance_m", a.arm_clearance_m);
    a.withdrawn_min_z_m = r.positive_or(p, "partner.", "withdrawn_min_z_m", a.withdrawn_min_z_m);
    a.still_speed_mps = r.positive_or(p, "partner.", "still_speed_mps", a.still_speed_mps);
    a.repoint_after_idle_s =
        r.positive_or(p, "partner.", "repoint_after_idle_s", a.repoint_after_idle_s);
    if (p.contains("say_last_one")) {
      r.field = "partner.say_last_one";
      if (!p["say_last_one"].is_boolean()) throw std::runtime_error("is not true or false");
      a.say_last_one = p["say_last_one"].get<bool>();
    }
    const json& w = r.object(p, "partner.", "workspace");
    a.workspace_min = r.numbers(w, "partner.workspace.", "min_m", 3);
    a.workspace_max = r.numbers(w, "partner.workspace.", "max_m", 3);
    if ((a.workspace_min.array() >= a.workspace_max.array()).any())
      throw std::runtime_error("min_m must be below max_m in every axis");
    const json& c = r.object(spec, "", "success");
    s.rest_height_tolerance_m =
        r.positive_or(c, "success.", "rest_height_tolerance_m", s.rest_height_tolerance_m);
    s.edge_margin_m = r.positive_or(c, "success.", "edge_margin_m", s.edge_margin_m);
    s.tilt_tolerance_rad = r.positive_or(c, "success.", "tilt_tolerance_rad", s.tilt_tolerance_rad);
    s.still_after_ok_m = r.positive_or(c, "success.", "still_after_ok_m", s.still_after_ok_m);
    if (s.edge_margin_m >= s.plate_radius_m) {
      r.field = "success.edge_margin_m";
      throw std::runtime_error("is not smaller than the plate's radius");
    }
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

const FruitSpec& PointedFruitTask::fruit(const std::string& name) const {
  for (const auto& f : spec_.fruits)
    if (f.name == name) return f;
  throw std::invalid_argument("pointed_fruit_pickup: no fruit \"" + name + "\"");
}

std::vector<std::string> PointedFruitTask::pointing_order(std::uint32_t seed) const {
  return draw_scene(spec_, seed).order;
}

Eigen::Vector2d PointedFruitTask::plate_place(std::uint32_t seed) const {
  return draw_scene(spec_, seed).plate;
}

FruitLayout PointedFruitTask::fruit_layout(std::uint32_t seed) const {
  return draw_scene(spec_, seed).fruits;
}

std::uint32_t PointedFruitTask::seed_of(const SimRobot& robot) {
  const auto it = robot.task_marks().find(kSeedMark);
  if (it == robot.task_marks().end())
    throw std::logic_error("pointed_fruit_pickup: the scene was not reset by this task (no seed)");
  return static_cast<std::uint32_t>(it->second);
}

std::string PointedFruitTask::objects_xml() const {
  const auto& s = spec_;
  const double h = s.plate_height_m / 2;
  std::string xml = "<body name=\"plate\" pos=\"0.3 0 0\"><freejoint name=\"plate\"/>";
  // Looks: the disc. Collision: an octagon of four boxes circumscribing it (as the pink plate:
  // MuJoCo's cylinder-box contact lets a wide flat cylinder sink into the table).
  xml += "<geom name=\"plate_disc\" type=\"cylinder\" size=\"" + numbers(&s.plate_radius_m, 1) +
         " " + numbers(&h, 1) + "\" pos=\"0 0 " + numbers(&h, 1) + "\" rgba=\"" +
         numbers(s.plate_rgba.data(), 4) + "\" mass=\"0.001\" contype=\"0\" conaffinity=\"0\"/>";
  const double half[3] = {s.plate_radius_m, s.plate_radius_m * std::tan(M_PI / 8), h};
  const double mass = s.plate_mass_kg / 4;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 4;
    const double quat[4] = {std::cos(a / 2), 0, 0, std::sin(a / 2)};
    xml += "<geom name=\"plate_" + std::to_string(k) + "\" type=\"box\" size=\"" +
           numbers(half, 3) + "\" pos=\"0 0 " + numbers(&h, 1) + "\" quat=\"" + numbers(quat, 4) +
           "\" rgba=\"" + numbers(s.plate_rgba.data(), 3) + " 0\" mass=\"" + numbers(&mass, 1) +
           "\" friction=\"" + numbers(&s.plate_friction, 1) + " 0.01 0.001\" condim=\"4\"/>";
  }
  xml += "</body>\n";
  xml += fruit_bodies_xml(s.fruits);
  return xml + human_hand_xml({}, {}, true);
}

void PointedFruitTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  robot.task_marks()[kSeedMark] = static_cast<double>(seed);
  // The gestures live in the model, which a reset of the data leaves as it was.
  set_hand_gesture(robot, HandGesture::grasp);
  set_hand_pose(robot, human_rest_pose());
  const Draw d = draw_scene(spec_, seed);
  geometry::Pose plate;
  plate.position = {d.plate.x(), d.plate.y(), 1e-4};
  robot.set_body_pose("plate", plate);
  for (std::size_t i = 0; i < spec_.fruits.size(); ++i) {
    geometry::Pose pose;
    pose.position = {d.fruits[i].x(), d.fruits[i].y(), 1e-4};
    pose.orientation = yaw_quat(d.fruits[i].z());
    robot.set_body_pose(spec_.fruits[i].name, pose);
  }
  robot.hold(0.3);  // the fruits and the plate settle on the table
  // After every physics step: when the OK sign first shows (the hand's geoms, read from the
  // model), the TCPs then; afterwards the farthest any TCP got from there.
  const std::vector<int> sites = tcp_sites(robot);
  robot.set_task_monitor([sites](SimRobot& r) {
    auto& marks = r.task_marks();
    if (!marks.count(kOkMark)) {
      if (hand_gesture(r) != HandGesture::ok) return;
      marks[kOkMark] = r.now();
      marks[kMotionMark] = 0.0;
      for (std::size_t a = 0; a < sites.size(); ++a) {
        const Eigen::Vector3d p = tcp_world(r, sites[a]);
        for (int k = 0; k < 3; ++k) marks[kOkTcpMark + std::to_string(a) + "." + "xyz"[k]] = p[k];
      }
      return;
    }
    double moved = marks[kMotionMark];
    for (std::size_t a = 0; a < sites.size(); ++a) {
      Eigen::Vector3d at;
      for (int k = 0; k < 3; ++k) at[k] = marks[kOkTcpMark + std::to_string(a) + "." + "xyz"[k]];
      moved = std::max(moved, (tcp_world(r, sites[a]) - at).norm());
    }
    marks[kMotionMark] = moved;
  });
}

bool PointedFruitTask::on_plate(const SimRobot& robot, const std::string& name) const {
  const auto& s = spec_;
  const auto plate = robot.body("plate").pose;
  const auto f = robot.body(name).pose;
  const double height = f.position.z() - (plate.position.z() + s.plate_height_m);
  const double off_centre = (f.position - plate.position).head<2>().norm();
  const double up = (f.orientation * Eigen::Vector3d::UnitZ()).z();
  const double tilt = std::acos(std::clamp(up, -1.0, 1.0));
  return std::abs(height) <= s.rest_height_tolerance_m &&
         off_centre <= s.plate_radius_m - s.edge_margin_m && tilt <= s.tilt_tolerance_rad &&
         !touched_by_arm(robot, name);
}

TaskCheck PointedFruitTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  const std::uint32_t seed = seed_of(robot);
  const auto order = pointing_order(seed);
  TaskCheck c;
  c.has_criterion = true;
  int placed = 0, wrong = 0;
  json fruits = json::object();
  for (const auto& f : s.fruits) {
    const bool pointed = std::find(order.begin(), order.end(), f.name) != order.end();
    const bool on = on_plate(robot, f.name);
    placed += pointed && on;
    wrong += !pointed && on;
    const auto p = robot.body(f.name).pose.position;
    fruits[f.name] = {{"pointed", pointed},
                      {"on_plate", on},
                      {"position_m", {p.x(), p.y(), p.z()}},
                      {"touched_by_robot", touched_by_arm(robot, f.name)}};
  }
  const auto& marks = robot.task_marks();
  const bool ok_shown = marks.count(kOkMark) > 0;
  const double moved = ok_shown ? marks.at(kMotionMark) : 0.0;
  const bool still = ok_shown && moved <= s.still_after_ok_m;
  const int count = static_cast<int>(order.size());
  c.success = ok_shown && still && placed == count && wrong == 0;
  c.progress =
      c.success ? 1.0 : std::clamp(static_cast<double>(placed - wrong) / count, 0.0, 1.0 - 1e-9);
  c.details = {{"pointed", order},
               {"pointed_on_plate", placed},
               {"other_fruits_on_plate", wrong},
               {"fruits", fruits},
               {"ok_shown", ok_shown},
               {"tcp_motion_after_ok_m", moved},
               {"still_after_ok", still},
               {"seed", seed}};
  if (ok_shown) c.details["ok_begun_s"] = marks.at(kOkMark);
  return c;
}

std::unique_ptr<SceneActor> PointedFruitTask::make_actor(SimRobot& robot,
                                                         std::uint32_t seed) const {
  return std::make_unique<PointingPartner>(*this, robot, seed);
}

std::unique_ptr<Task> make_pointed_fruit_pickup(const json& spec, TaskInfo info) {
  TaskSpecReader r;
  std::vector<FruitSpec> fruits;
  try {
    const std::string from = r.text(spec, "", "fruits_from_task");
    const auto donor = make_task(from);
    const auto* fruit_task = dynamic_cast<const FruitArrangementTask*>(donor.get());
    if (!fruit_task) throw std::runtime_error("\"" + from + "\" is not a task of kind \"fruit\"");
    fruits = fruit_task->fruits();
  } catch (const std::invalid_argument& e) {
    r.fail(std::runtime_error(e.what()));
  } catch (const std::exception& e) {
    r.fail(e);
  }
  return std::make_unique<PointedFruitTask>(spec, std::move(info), std::move(fruits));
}

// ---- the simulated person ----

PointingPartner::PointingPartner(const PointedFruitTask& task, SimRobot& robot, std::uint32_t seed)
    : task_(task),
      order_(task.pointing_order(seed)),
      // Its own stream: the timing does not shift the scene's draws.
      rng_(seed ^ 0x9e3779b9u),
      tcp_sites_(tcp_sites(robot)) {
  for (const auto& name : robot_body_names(robot.profile())) {
    const int b = mj_name2id(robot.model(), mjOBJ_BODY, name.c_str());
    if (b >= 0) arm_bodies_.push_back(b);
  }
  for (int s : tcp_sites_) last_tcp_.push_back(tcp_world(robot, s));
  last_sample_s_ = robot.now();
  still_since_s_ = robot.now();
  from_ = to_ = human_rest_pose();
  set_hand_gesture(robot, HandGesture::grasp);
  set_hand_pose(robot, from_);
  in_workspace_ = hand_in_workspace(from_, HandGesture::grasp);
  cue_s_ = robot.now();
  react_until_s_ = cue_s_ + draw(task_.spec().partner.reaction_s);
  phase_ = Phase::reacting;
  target_ = order_.empty() ? "" : order_[0];
}

double PointingPartner::draw(const std::array<double, 2>& range) { return uniform(rng_, range); }

std::vector<ActorMessage> PointingPartner::take_messages() {
  std::vector<ActorMessage> out;
  out.swap(messages_);
  return out;
}

std::string PointingPartner::shown_target() const {
  if (target_.empty() || points_.empty() || points_.back().fruit != target_ ||
      points_.back().hold_s < 0)
    return "";
  return target_;
}

std::string PointingPartner::pointing_at() const {
  return phase_ == Phase::holding && !showing_ok_ ? target_ : "";
}

bool PointingPartner::hand_in_workspace(const HandKeyframe& pose, HandGesture gesture) const {
  const auto& a = task_.spec().partner;
  const Eigen::Quaterniond q = hand_orientation(pose.yaw, pose.pitch);
  for (const auto& s : gesture_hull(gesture)) {
    const Eigen::Vector3d p = pose.position + q * s.centre;
    if ((p.array() + s.radius >= a.workspace_min.array()).all() &&
        (p.array() - s.radius <= a.workspace_max.array()).all())
      return true;
  }
  return false;
}

bool PointingPartner::path_clear(SimRobot& robot, const HandKeyframe& from, const HandKeyframe& to,
                                 HandGesture gesture, double from_u) const {
  const double clearance = task_.spec().partner.arm_clearance_m;
  const auto hull = gesture_hull(gesture);
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  // Poses at most 2 cm apart on a grid fixed for the move: a check part-way through tests the
  // same poses ahead as the check before it started.
  const int samples =
      std::max(4, static_cast<int>(std::ceil((to.position - from.position).norm() / kPathStep_m)));
  for (int k = 0; k <= samples; ++k) {
    const double u = static_cast<double>(k) / samples;
    if (u < from_u) continue;
    const HandKeyframe p = blend_hand_poses(from, to, u);
    const Eigen::Quaterniond q = hand_orientation(p.yaw, p.pitch);
    for (const auto& s : hull) {
      const Eigen::Vector3d c = p.position + q * s.centre;
      for (int b : arm_bodies_) {
        // A body whose origin is far off cannot be near (arm links are under 0.35 m long).
        if ((Eigen::Vector3d(d->xpos + 3 * b) - c).norm() > 0.4 + s.radius + clearance) continue;
        if (body_surface_distance(m, d, b, c) < s.radius + clearance) return false;
      }
    }
  }
  return true;
}

bool PointingPartner::choose_pointing_pose(SimRobot& robot, const std::string& fruit,
                                           HandKeyframe& pose) {
  const auto& spec = task_.spec();
  const auto& a = spec.partner;
  const FruitSpec& f = task_.fruit(fruit);
  const Eigen::Vector3d centre =
      robot.body(fruit).pose.position + Eigen::Vector3d(0, 0, f.grasp_height_m);
  const double distance = draw(a.fingertip_distance_m), elevation = draw(a.elevation_rad);
  const Eigen::Vector3d rest = human_rest_pose().position;
  const double towards_rest = std::atan2(rest.y() - centre.y(), rest.x() - centre.x());
  // Headings from the fruit towards the human's side, nearest the rest pose's first.
  std::vector<double> headings;
  // Over the table from the human's side, or reaching round to the side edges (up to 100 deg).
  for (int k = -10; k <= 10; ++k) headings.push_back(k * 10.0 * M_PI / 180.0);
  std::stable_sort(headings.begin(), headings.end(), [&](double x, double y) {
    return std::abs(std::remainder(x - towards_rest, 2 * M_PI)) <
           std::abs(std::remainder(y - towards_rest, 2 * M_PI));
  });
  double best_score = -1e9;
  bool found = false;
  for (double h : headings) {
    const Eigen::Vector3d dir(std::cos(elevation) * std::cos(h), std::cos(elevation) * std::sin(h),
                              std::sin(elevation));
    const Eigen::Vector3d tip = centre + distance * dir;
    // The finger's line as a viewer from above reads it: from the hand to past the fruit.
    const Eigen::Vector2d beyond =
        centre.head<2>() - kHandBeyondFruit_m * dir.head<2>().normalized();
    const Eigen::Vector2d hand_end = tip.head<2>() + 0.12 * dir.head<2>().normalized();
    double score = 1.0;
    for (const auto& other : spec.fruits) {
      if (other.name == fruit) continue;
      const Eigen::Vector2d o = robot.body(other.name).pose.position.head<2>();
      score = std::min(score, segment_distance(o, beyond, hand_end) - other.footprint_m);
    }
    const HandKeyframe candidate = pointing_pose(tip, centre);
    // Better lines first; among lines clear of the other fruits the first (nearest the rest).
    const double rank = std::min(score, kRayClearance_m);
    if (rank <= best_score) continue;
    if (!path_clear(robot, from_, candidate, HandGesture::point, 0.0)) continue;
    best_score = rank;
    pose = candidate;
    found = true;
    if (score >= kRayClearance_m) break;
  }
  return found;
}

void PointingPartner::start_move(SimRobot& robot, const HandKeyframe& to, HandGesture gesture,
                                 double duration) {
  to_ = to;
  move_s_ = duration;
  move_done_s_ = 0.0;
  if (gesture != gesture_) {
    gesture_ = gesture;
    set_hand_gesture(robot, gesture);
  }
}

void PointingPartner::sense_arms(SimRobot& robot) {
  const auto& a = task_.spec().partner;
  const double dt = robot.now() - last_sample_s_;
  if (dt <= 0) return;
  bool still = true, high = true;
  for (std::size_t i = 0; i < tcp_sites_.size(); ++i) {
    const Eigen::Vector3d p = tcp_world(robot, tcp_sites_[i]);
    still = still && (p - last_tcp_[i]).norm() / dt <= a.still_speed_mps;
    high = high && p.z() >= a.withdrawn_min_z_m;
    last_tcp_[i] = p;
  }
  last_sample_s_ = robot.now();
  if (!still)
    still_since_s_ = -1;
  else if (still_since_s_ < 0)
    still_since_s_ = robot.now();
  withdrawn_ = still && high;
}

void PointingPartner::step(SimRobot& robot) {
  ++steps_;
  const auto& a = task_.spec().partner;
  const double now = robot.now();
  const double dt = robot.timestep();
  if (steps_ % kSenseEvery == 0) sense_arms(robot);
  switch (phase_) {
    case Phase::finished:
      break;
    case Phase::waiting: {
      // The cue: the target on the plate and the arms withdrawn; or, the target still not
      // there, the arms idle long enough that the person points again.
      if (steps_ % kSenseEvery != 0) break;
      const bool placed = !target_.empty() && task_.on_plate(robot, target_);
      if (placed && withdrawn_) {
        ++next_;
        showing_ok_ = next_ >= order_.size();
        target_ = showing_ok_ ? "" : order_[next_];
        cue_s_ = now;
        react_until_s_ = now + draw(a.reaction_s);
        phase_ = Phase::reacting;
      } else if (!placed && !target_.empty() && still_since_s_ >= 0 &&
                 now - still_since_s_ >= a.repoint_after_idle_s &&
                 now - points_.back().back_s >= a.repoint_after_idle_s) {
        cue_s_ = now;
        react_until_s_ = now;
        phase_ = Phase::reacting;
      }
      break;
    }
    case Phase::reacting: {
      if (now < react_until_s_ || steps_ % kRetryEvery != 0 || !withdrawn_) break;
      HandKeyframe pose;
      blocked_ = true;  // until a clear path is found
      if (showing_ok_) {
        pose.position = a.ok_position;
        pose.yaw = M_PI;  // fingers towards the robot, palm (and ring) up to the top camera
        pose.pitch = 0.0;
        if (!path_clear(robot, from_, pose, HandGesture::ok, 0.0)) break;
        start_move(robot, pose, HandGesture::ok, draw(a.move_s));
        ok_begun_s_ = now;
        ok_record_ = {{"begun_s", now}, {"cue_s", cue_s_}};
        if (a.say_last_one) messages_.push_back({now, "That was the last one."});
      } else {
        if (!choose_pointing_pose(robot, target_, pose)) break;
        start_move(robot, pose, HandGesture::point, draw(a.move_s));
        Point p;
        p.fruit = target_;
        p.start_s = now;
        p.fingertip = pose.position;
        p.cue_s = cue_s_;
        p.repeat = !points_.empty() && points_.back().fruit == target_;
        points_.push_back(p);
      }
      blocked_ = false;
      phase_ = Phase::moving_in;
      break;
    }
    case Phase::moving_in:
    case Phase::moving_out: {
      // Coming in, pauses while an arm is near the rest of its path; a point paused long turns
      // back and is tried again (the arms cannot move while the hand is over the table).
      const double u = move_done_s_ / move_s_;
      if (phase_ == Phase::moving_in && steps_ % kRetryEvery == 0) {
        const bool was = paused_;
        paused_ = !path_clear(robot, from_, to_, gesture_, u);
        if (paused_ && !was) paused_since_s_ = now;
        if (paused_ && !showing_ok_ && now - paused_since_s_ >= kGiveUpPause_s) {
          from_ = blend_hand_poses(from_, to_, u);
          start_move(robot, human_rest_pose(), gesture_, draw(a.move_s));
          points_.back().aborted = true;
          paused_ = false;
          phase_ = Phase::moving_out;
          break;
        }
      }
      if (!paused_) move_done_s_ = std::min(move_s_, move_done_s_ + dt);
      if (move_done_s_ < move_s_) break;
      from_ = to_;  // arrived: the next move starts here
      if (phase_ == Phase::moving_in) {
        hold_until_s_ = now + draw(showing_ok_ ? a.ok_hold_s : a.point_hold_s);
        if (showing_ok_)
          ok_record_["held_s"] = now;
        else
          points_.back().hold_s = now;
        phase_ = Phase::holding;
      } else {
        gesture_ = HandGesture::grasp;
        set_hand_gesture(robot, gesture_);
        if (showing_ok_) {
          ok_record_["back_s"] = now;
          phase_ = Phase::finished;
        } else if (points_.back().aborted) {
          points_.back().back_s = now;
          react_until_s_ = now;  // straight back in when a path is clear
          phase_ = Phase::reacting;
        } else {
          points_.back().back_s = now;
          phase_ = Phase::waiting;
        }
      }
      break;
    }
    case Phase::holding:
      if (now < hold_until_s_) break;
      if (showing_ok_)
        ok_record_["leave_s"] = now;
      else
        points_.back().leave_s = now;
      start_move(robot, human_rest_pose(), gesture_, draw(a.move_s));
      phase_ = Phase::moving_out;
      break;
  }
  const HandKeyframe pose =
      blend_hand_poses(from_, to_, move_s_ > 0 ? move_done_s_ / move_s_ : 1.0);
  set_hand_pose(robot, pose);
  in_workspace_ = hand_in_workspace(pose, gesture_);
}

json PointingPartner::record() const {
  json points = json::array();
  for (const auto& p : points_) {
    json j = {{"fruit", p.fruit},
              {"cue_s", p.cue_s},
              {"start_s", p.start_s},
              {"pointing_from_s", p.hold_s},
              {"withdraw_s", p.leave_s},
              {"back_s", p.back_s},
              {"fingertip_m", {p.fingertip.x(), p.fingertip.y(), p.fingertip.z()}},
              {"repeat", p.repeat},
              {"turned_back", p.aborted}};
    points.push_back(j);
  }
  json r = {{"order", order_}, {"points", points}, {"finished", phase_ == Phase::finished}};
  r["ok"] = ok_record_;
  return r;
}

// ---- the scripted oracle ----

namespace {

// Waits for a point, picks the pointed fruit (privileged: the partner's target) when the hand
// has left, sets it on a free place of the plate with the arm on its side, withdraws the arm,
// and replies done once the OK sign has begun.
class PointedFruitOracle : public Oracle {
 public:
  PointedFruitOracle(const PointedFruitTask& task, SimRobot& robot) : task_(task), robot_(robot) {
    for (const auto& arm : robot.arm_names())
      pad_below_tcp_.push_back(pad_reach_below_tcp(robot, arm));
    arm_yaw_.assign(robot.arm_names().size(), 0.0);
  }

  std::string next_reply() override {
    auto* partner = dynamic_cast<PointingPartner*>(robot_.scene_actor());
    if (!partner)
      return give_up_call("there is no person in the scene to point at fruit",
                          "this task needs its simulated partner (Task::make_actor)");
    if (!partner->ok_begun() && robot_.human_in_workspace())
      return wait_call("waiting for the hand to leave the table");
    if (fruit_.empty()) {
      if (partner->ok_begun()) {
        if (!withdrawn_all()) return withdraw_next();
        return done_call(
            "the person showed the OK sign after every fruit they pointed at was on "
            "the plate",
            "waited for each point and for the hand to leave before moving");
      }
      if (partner->waiting_for_arms() && withdrawn_all()) return make_way(*partner);
      const std::string target = partner->shown_target();
      if (target.empty() || task_.on_plate(robot_, target))
        return withdrawn_all() ? wait_call("waiting for the person to point at a fruit")
                               : withdraw_next();
      fruit_ = target;
      plain_carry_ = false;
      approach_tries_ = 0;
      failed_slots_.clear();
      choose_arm();
      phase_ = Phase::approach;
      retries_ = 0;
    }
    return pick_and_place();
  }

 private:
  enum class Phase { approach, open, descend, close, carry, release, retreat };
  const PointedFruitTask& task_;
  SimRobot& robot_;
  std::vector<double> pad_below_tcp_;
  std::string fruit_;
  int arm_ = 0;
  Phase phase_ = Phase::approach;
  int retries_ = 0;
  double yaw_ = 0.0;
  Eigen::Vector2d slot_ = Eigen::Vector2d::Zero();
  std::vector<double> arm_yaw_;  //!< per arm: the tool's yaw it was last sent to
  bool plain_carry_ = false;     //!< the carry was refused: turn the tool to the place's azimuth
  int approach_tries_ = 0;       //!< refused approaches of this fruit
  double carry_yaw_ = 0.0;
  std::vector<Eigen::Vector2d> failed_slots_;  //!< places no carry reached (this fruit)
  int make_way_tries_ = 0;

  const robot::ArmMount& mount(int a) const {
    return robot_.profile().arms[static_cast<std::size_t>(a)];
  }
  Eigen::Vector3d in_base(int a, const Eigen::Vector3d& w) const {
    return mount(a).base_in_world.inverse().transform(w);
  }
  Eigen::Vector3d tcp(int a) { return robot_.measure()[static_cast<std::size_t>(a)].tcp.position; }
  double grasp_z(double want) const {
    return std::max(want, pad_below_tcp_[static_cast<std::size_t>(arm_)] + kPadClearance);
  }
  std::string move(int a, const std::vector<Eigen::Vector4d>& poses, const std::string& note) {
    arm_yaw_[static_cast<std::size_t>(a)] = poses.back().w();
    return single_arm_move_call(robot_.arm_names(), a, poses, note);
  }
  std::string gripper(double opening, const std::string& note) {
    return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
  }
  //! At the tool's yaw now: turning it on the way up met a joint limit.
  static Eigen::Vector4d withdrawn_pose(double yaw) {
    return {kWithdrawn.x(), kWithdrawn.y(), kWithdrawn.z(), yaw};
  }
  bool withdrawn(int a) { return tcp(a).z() >= task_.spec().partner.withdrawn_min_z_m + 0.02; }
  bool withdrawn_all() {
    for (std::size_t a = 0; a < robot_.arm_names().size(); ++a)
      if (!withdrawn(static_cast<int>(a))) return false;
    return true;
  }
  std::string withdraw_next() {
    for (std::size_t a = 0; a < robot_.arm_names().size(); ++a)
      if (!withdrawn(static_cast<int>(a))) {
        const auto t = tcp(static_cast<int>(a));
        const double yaw = arm_yaw_[a];
        return move(static_cast<int>(a),
                    {{t.x(), t.y(), kCruiseZ + 0.04, yaw}, withdrawn_pose(yaw)},
                    "withdraw the arm so that the person can reach over the table");
      }
    return wait_call("waiting");
  }

  // The person waits for an arm in the way of its hand: the arm nearest where the hand goes
  // moves to another withdrawn place, the one farthest from there (the next try the next one).
  std::string make_way(const PointingPartner& partner) {
    const std::string next = partner.next_target();
    const Eigen::Vector3d goal =
        next.empty() ? task_.spec().partner.ok_position : robot_.body(next).pose.position;
    const Eigen::Vector2d spot = goal.head<2>();
    int arm = 0;
    double nearest = 1e9;
    for (std::size_t a = 0; a < robot_.arm_names().size(); ++a) {
      const Eigen::Vector3d w =
          mount(static_cast<int>(a)).base_in_world.transform(tcp(static_cast<int>(a)));
      if ((w.head<2>() - spot).norm() < nearest) {
        nearest = (w.head<2>() - spot).norm();
        arm = static_cast<int>(a);
      }
    }
    const double out = mount(arm).base_in_world.position.y() >= 0 ? 1.0 : -1.0;
    std::vector<Eigen::Vector3d> places = {
        kWithdrawn, {0.2, 0.0, 0.15}, {0.3, 0.1 * out, 0.15}, {0.2, 0.1 * out, 0.18}};
    std::stable_sort(places.begin(), places.end(),
                     [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
                       return (mount(arm).base_in_world.transform(x).head<2>() - spot).norm() >
                              (mount(arm).base_in_world.transform(y).head<2>() - spot).norm();
                     });
    const Eigen::Vector3d p = places[static_cast<std::size_t>(make_way_tries_++) % places.size()];
    const double yaw = arm_yaw_[static_cast<std::size_t>(arm)];
    return move(arm, {{p.x(), p.y(), p.z(), yaw}},
                "make way for the person's hand: withdraw the arm farther from the fruit");
  }

  void choose_arm() {
    const Eigen::Vector2d f = robot_.body(fruit_).pose.position.head<2>();
    arm_ = 0;
    for (std::size_t a = 1; a < robot_.profile().arms.size(); ++a)
      if ((mount(static_cast<int>(a)).base_in_world.position.head<2>() - f).norm() <
          (mount(arm_).base_in_world.position.head<2>() - f).norm())
        arm_ = static_cast<int>(a);
  }

  // The place on the plate farthest from the fruits already on it (by their footprints), within
  // the arm's reach and the plate's inner rim.
  Eigen::Vector2d choose_slot() const {
    const auto& s = task_.spec();
    const Eigen::Vector2d plate = robot_.body("plate").pose.position.head<2>();
    const Eigen::Vector2d base = mount(arm_).base_in_world.position.head<2>();
    const double own = task_.fruit(fruit_).footprint_m;
    const double inner = s.plate_radius_m - s.edge_margin_m - 0.015;
    Eigen::Vector2d best = plate;
    double best_clear = -1e9, best_base = 1e9;
    for (double x = -inner; x <= inner + 1e-9; x += kSlotStep)
      for (double y = -inner; y <= inner + 1e-9; y += kSlotStep) {
        const Eigen::Vector2d p = plate + Eigen::Vector2d(x, y);
        if (std::hypot(x, y) > inner || (p - base).norm() > kOracleReach) continue;
        if (std::any_of(failed_slots_.begin(), failed_slots_.end(),
                        [&](const Eigen::Vector2d& q) { return (q - p).norm() < 0.03; }))
          continue;
        double clear = 1.0;
        for (const auto& f : s.fruits) {
          if (f.name == fruit_ || !task_.on_plate(robot_, f.name)) continue;
          clear = std::min(clear, (robot_.body(f.name).pose.position.head<2>() - p).norm() -
                                      f.footprint_m - own);
        }
        // Clear enough counts alike; then the nearer the arm the better.
        const double c = std::min(clear, 0.01);
        const double to_base = (p - base).norm();
        if (c > best_clear + 1e-9 || (std::abs(c - best_clear) <= 1e-9 && to_base < best_base)) {
          best_clear = c;
          best_base = to_base;
          best = p;
        }
      }
    return best;
  }

  double plate_top() const {
    return robot_.body("plate").pose.position.z() + task_.spec().plate_height_m;
  }
  // The TCP where the fruit is let go over slot_, in the arm's base frame.
  Eigen::Vector3d place_in_base() const {
    return in_base(
        arm_, {slot_.x(), slot_.y(), plate_top() + grasp_z(task_.fruit(fruit_).grasp_height_m)});
  }

  std::string pick_and_place() {
    const auto& spec = task_.fruit(fruit_);
    const auto truth = robot_.body(fruit_);
    const auto t = tcp(arm_);
    const double base_yaw = block_yaw(mount(arm_).base_in_world.orientation);
    const Eigen::Vector3d f = in_base(
        arm_, {truth.pose.position.x(), truth.pose.position.y(), grasp_z(spec.grasp_height_m)});
    switch (phase_) {
      case Phase::approach: {
        // Across the fruit's narrow side (its body y), the equivalent yaw nearest the azimuth.
        const double az = std::atan2(f.y(), f.x());
        yaw_ = az + wrap_half(block_yaw(truth.pose.orientation) - base_yaw - az);
        // A refused approach is tried at the other equivalent yaw (the wrist turned the other
        // way), then with the other arm.
        if (approach_tries_ % 2 == 1) yaw_ = std::remainder(yaw_ + M_PI, 2 * M_PI);
        std::vector<Eigen::Vector4d> path;
        // From home by the withdrawn pose (turning the tool down in place at home meets a joint
        // limit), else straight over.
        if (t.z() > kWithdrawn.z() + 0.05) path.push_back(withdrawn_pose(0.0));
        path.push_back({f.x(), f.y(), kCruiseZ, yaw_});
        phase_ = Phase::open;
        return move(arm_, path, "above the " + fruit_ + " the person pointed at");
      }
      case Phase::open:
        if ((t.head<2>() - f.head<2>()).norm() > 0.01) {
          if (++approach_tries_ >= 6) {  // wait for the person to point again, then afresh
            fruit_.clear();
            return wait_call("no arm reached the fruit; waiting for the next gesture");
          }
          if (approach_tries_ % 2 == 0)
            arm_ = (arm_ + 1) % static_cast<int>(robot_.arm_names().size());
          phase_ = Phase::approach;
          return pick_and_place();
        }
        phase_ = Phase::descend;
        return gripper(kPregrasp, "open before descending onto the " + fruit_);
      case Phase::descend:
        phase_ = Phase::close;
        return move(arm_, {{f.x(), f.y(), f.z(), yaw_}}, "descend around the " + fruit_);
      case Phase::close:
        phase_ = Phase::carry;
        return gripper(0.0, "grasp the " + fruit_);
      case Phase::carry: {
        if (robot_.measure()[static_cast<std::size_t>(arm_)].gripper_normalized < kHeldMin) {
          if (++retries_ > 3) {
            fruit_.clear();
            return give_up_call("the gripper kept missing the pointed fruit",
                                "closed on nothing four times at the fruit's widest section");
          }
          phase_ = Phase::approach;
          return gripper(kPregrasp, "missed the " + fruit_ + "; open and retry");
        }
        // A carry the planner refused is tried again turning the tool to the place's azimuth,
        // and after that to another place.
        if (!plain_carry_) slot_ = choose_slot();
        const Eigen::Vector3d p = place_in_base();
        const double place_yaw = plain_carry_ ? std::atan2(p.y(), p.x()) : yaw_;
        phase_ = Phase::release;
        std::vector<Eigen::Vector4d> path = {{f.x(), f.y(), kCruiseZ, yaw_},
                                             {p.x(), p.y(), kCruiseZ + plate_top(), place_yaw},
                                             {p.x(), p.y(), p.z() + kPlaceDrop, place_yaw}};
        carry_yaw_ = place_yaw;
        return move(arm_, path, "carry the " + fruit_ + " over the plate and lower it onto it");
      }
      case Phase::release: {
        const Eigen::Vector3d p = place_in_base();
        if ((t.head<2>() - p.head<2>()).norm() > 0.015) {
          if (!plain_carry_) {
            plain_carry_ = true;
            phase_ = Phase::carry;
            return pick_and_place();
          }
          failed_slots_.push_back(slot_);
          plain_carry_ = false;
          phase_ = Phase::carry;
          return pick_and_place();
        }
        yaw_ = carry_yaw_;
        phase_ = Phase::retreat;
        return gripper(kPregrasp, "the " + fruit_ + " rests on the plate; release");
      }
      case Phase::retreat: {
        fruit_.clear();
        return move(arm_, {{t.x(), t.y(), kCruiseZ + 0.04, yaw_}, withdrawn_pose(yaw_)},
                    "lift clear of the plate and withdraw the arm for the person");
      }
    }
    return wait_call("waiting");
  }
};

}  // namespace

std::unique_ptr<Oracle> PointedFruitTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<PointedFruitOracle>(*this, robot);
}

}  // namespace gptpolicy::sim::tasks
