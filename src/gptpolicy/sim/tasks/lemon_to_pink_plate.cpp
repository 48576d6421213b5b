#include "gptpolicy/sim/tasks/lemon_to_pink_plate.hpp"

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

constexpr double kCruiseZ = 0.08;        //!< TCP height for transport above the table
constexpr double kPregrasp = 0.8;        //!< opening before the lemon grasp and at release
constexpr double kTowelPregrasp = 0.6;   //!< narrower: the neighbouring nodes stay outside
constexpr double kPlaceDrop = 0.004;     //!< the lemon is released this far above its rest
constexpr double kPadClearance = 0.003;  //!< finger pads above the table at a grasp
constexpr double kHeldMin = 0.1;         //!< a closed gripper above this holds the lemon
constexpr double kTowelLiftZ = 0.16;     //!< TCP height of the carry: the towel hangs clear
constexpr double kTowelDropZ = 0.07;  //!< TCP height at which the towel is let go beside the plate
constexpr double kTowelAside = 0.33;  //!< the drop point's distance from the plate's centre (y)
//! A pinch that slips still drags the towel some way (ARX X5 seed 1: off at the third).
constexpr int kTowelAttempts = 8;
constexpr double kReach = 0.42;  //!< tool-down reach from a base the oracle plans for

}  // namespace

HiddenPlateTask::HiddenPlateTask(const json& spec, TaskInfo info) : Task(std::move(info), true) {
  TaskSpecReader r;
  auto& s = spec_;
  try {
    const json& plate = r.object(spec, "", "plate");
    s.plate_radius_m = r.positive(plate, "plate.", "radius_m");
    s.plate_height_m = r.positive(plate, "plate.", "height_m");
    s.plate_mass_kg = r.positive_or(plate, "plate.", "mass_kg", s.plate_mass_kg);
    s.plate_friction = r.positive_or(plate, "plate.", "friction", s.plate_friction);
    if (plate.contains("rgba")) s.plate_rgba = r.numbers(plate, "plate.", "rgba", 4);

    const json& lemon = r.object(spec, "", "lemon");
    s.lemon_grasp_height_m = r.positive(lemon, "lemon.", "grasp_height_m");
    const json& geoms = r.member(lemon, "lemon.", "geoms");
    if (!geoms.is_array() || geoms.empty()) throw std::runtime_error("is not a non-empty array");
    for (std::size_t k = 0; k < geoms.size(); ++k) {
      const std::string gw = "lemon.geoms[" + std::to_string(k) + "].";
      LemonGeom g;
      g.type = r.text(geoms[k], gw, "type");
      const std::size_t n = g.type == "sphere"                           ? 1
                            : (g.type == "ellipsoid" || g.type == "box") ? 3
                                                                         : 0;
      if (n == 0) throw std::runtime_error("is not one of sphere, ellipsoid, box");
      const Eigen::VectorXd size = r.numbers(geoms[k], gw, "size", n);
      for (int i = 0; i < size.size(); ++i) {
        if (size[i] <= 0) throw std::runtime_error("holds a size that is not positive");
        g.size.push_back(size[i]);
      }
      if (geoms[k].contains("pos")) g.pos = r.numbers(geoms[k], gw, "pos", 3);
      if (geoms[k].contains("rgba")) g.rgba = r.numbers(geoms[k], gw, "rgba", 4);
      g.mass = r.positive_or(geoms[k], gw, "mass", g.mass);
      if (geoms[k].contains("collide")) {
        const json& c = r.member(geoms[k], gw, "collide");
        if (!c.is_boolean()) throw std::runtime_error("is not true or false");
        g.collide = c.get<bool>();
      }
      s.lemon.push_back(std::move(g));
    }

    s.towel = parse_cloth_spec(r.object(spec, "", "towel"), "towel.");
    if (s.towel.width_m() < 2 * s.plate_radius_m + 0.04) {
      r.field = "towel.spacing_m";
      throw std::runtime_error("the towel is too small to cover the plate with 2 cm to spare");
    }

    const json& layout = r.object(spec, "", "layout");
    s.plate_x = r.range(r.object(layout, "layout.", "plate"), "layout.plate.", "x");
    s.plate_y = r.range(layout["plate"], "layout.plate.", "y");
    s.towel_offset_m = r.number(layout, "layout.", "towel_offset_m");
    s.towel_yaw = r.range(layout, "layout.", "towel_yaw");
    s.lemon_x = r.range(r.object(layout, "layout.", "lemon"), "layout.lemon.", "x");
    s.lemon_abs_y = r.range(layout["lemon"], "layout.lemon.", "abs_y");
    s.lemon_yaw = r.range(layout["lemon"], "layout.lemon.", "yaw");

    const json& rule = r.object(spec, "", "success");
    for (auto [key, value] : {std::pair{"rest_height_tolerance_m", &s.rest_height_tolerance_m},
                              {"edge_margin_m", &s.edge_margin_m},
                              {"tilt_tolerance_rad", &s.tilt_tolerance_rad},
                              {"open_min", &s.open_min},
                              {"uncovered_max_share", &s.uncovered_max_share},
                              {"cover_radius_m", &s.cover_radius_m},
                              {"lifted_m", &s.lifted_m}})
      *value = r.positive(rule, "success.", key);
    if (s.edge_margin_m >= s.plate_radius_m) {
      r.field = "success.edge_margin_m";
      throw std::runtime_error("is not smaller than the plate's radius");
    }
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string HiddenPlateTask::objects_xml() const {
  const auto& s = spec_;
  const double h = s.plate_height_m / 2;
  std::string xml = "<body name=\"plate\" pos=\"0.3 0 0\"><freejoint name=\"plate\"/>";
  // Looks: the pink disc. Collision: an octagon of four boxes circumscribing it (MuJoCo's
  // cylinder-box contact let a wide flat cylinder sink half its height into the table).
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
  xml += "<body name=\"lemon\" pos=\"0.3 0.25 0\"><freejoint name=\"lemon\"/>";
  for (std::size_t k = 0; k < s.lemon.size(); ++k) {
    const auto& g = s.lemon[k];
    xml += "<geom name=\"lemon_" + std::to_string(k) + "\" type=\"" + g.type + "\" size=\"" +
           numbers(g.size.data(), g.size.size()) + "\" pos=\"" + numbers(g.pos.data(), 3) +
           "\" rgba=\"" + numbers(g.rgba.data(), 4) + "\" mass=\"" + numbers(&g.mass, 1) + "\"";
    // Torsional friction (condim 4) keeps the lemon from spinning away on its base.
    xml +=
        g.collide ? " friction=\"1 0.01 0.001\" condim=\"4\"" : " contype=\"0\" conaffinity=\"0\"";
    xml += "/>";
  }
  xml += "</body>\n";
  xml += cloth_xml(s.towel);
  return xml;
}

void HiddenPlateTask::reset(SimRobot& robot, std::uint32_t seed) const {
  const auto& s = spec_;
  robot.reset();
  std::mt19937 rng(seed);
  geometry::Pose plate;
  plate.position = {uniform(rng, s.plate_x), uniform(rng, s.plate_y), 1e-4};
  robot.set_body_pose("plate", plate);
  const double side = std::uniform_int_distribution<int>(0, 1)(rng) ? 1.0 : -1.0;
  geometry::Pose lemon;
  lemon.position = {uniform(rng, s.lemon_x), side * uniform(rng, s.lemon_abs_y), 1e-4};
  lemon.orientation = yaw_quat(uniform(rng, s.lemon_yaw));
  robot.set_body_pose("lemon", lemon);
  // The towel starts flat at the plate's top height and drapes over it as it settles.
  geometry::Pose towel;
  const double off = s.towel_offset_m;
  towel.position = {plate.position.x() + uniform(rng, {-off, off}),
                    plate.position.y() + uniform(rng, {-off, off}), s.plate_height_m + 0.001};
  towel.orientation = yaw_quat(uniform(rng, s.towel_yaw));
  place_cloth(robot, s.towel, towel, rng);
  robot.hold(0.8);  // the towel drapes over the plate and the lemon settles
}

std::vector<Eigen::Vector3d> HiddenPlateTask::plate_points(SimRobot& robot) const {
  const auto p = robot.body("plate").pose;
  const double top = p.position.z() + spec_.plate_height_m;
  std::vector<Eigen::Vector3d> out = {{p.position.x(), p.position.y(), top}};
  // Rings 1 cm apart out to the rim, a point every 1 cm or so along each.
  for (double r = 0.01; r <= spec_.plate_radius_m + 1e-9; r += 0.01) {
    const int n = std::max(6, static_cast<int>(std::ceil(2 * M_PI * r / 0.01)));
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      out.emplace_back(p.position.x() + r * std::cos(a), p.position.y() + r * std::sin(a), top);
    }
  }
  return out;
}

double HiddenPlateTask::covered_share(SimRobot& robot) const {
  const auto points = plate_points(robot);
  const auto nodes = cloth_nodes(robot, spec_.towel);
  int covered = 0;
  for (const auto& q : points)
    for (const auto& n : nodes)
      if (n.z() > q.z() && (n - q).head<2>().norm() <= spec_.cover_radius_m) {
        ++covered;
        break;
      }
  return static_cast<double>(covered) / static_cast<double>(points.size());
}

TaskCheck HiddenPlateTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  TaskCheck c;
  c.has_criterion = true;
  const auto plate = robot.body("plate").pose;
  const auto lemon = robot.body("lemon").pose;
  const double top = plate.position.z() + s.plate_height_m;
  const double height = lemon.position.z() - top;
  const double off_centre = (lemon.position - plate.position).head<2>().norm();
  const double up = (lemon.orientation * Eigen::Vector3d::UnitZ()).z();
  const double tilt = std::acos(std::clamp(up, -1.0, 1.0));
  const bool lemon_touched = touched_by_arm(robot, "lemon");
  const bool plate_touched = touched_by_arm(robot, "plate");
  const auto arms = robot.measure();
  bool open = true;
  json openings = json::array();
  for (const auto& a : arms) {
    open = open && a.gripper_normalized >= s.open_min;
    openings.push_back(a.gripper_normalized);
  }
  const double covered = covered_share(robot);
  const bool uncovered = covered < s.uncovered_max_share;
  const bool on_plate = std::abs(height) <= s.rest_height_tolerance_m &&
                        off_centre <= s.plate_radius_m - s.edge_margin_m &&
                        tilt <= s.tilt_tolerance_rad;
  const bool grasped = lemon_touched && lemon.position.z() > s.lifted_m;
  c.success = on_plate && open && !lemon_touched && !plate_touched;
  const int stages = static_cast<int>(uncovered) + static_cast<int>(grasped || on_plate);
  c.progress = c.success ? 1.0 : std::min(stages / 3.0, 1.0 - 1e-9);
  c.details = {{"lemon_position_m", {lemon.position.x(), lemon.position.y(), lemon.position.z()}},
               {"plate_position_m", {plate.position.x(), plate.position.y(), plate.position.z()}},
               {"lemon_above_plate_top_m", height},
               {"lemon_off_plate_centre_m", off_centre},
               {"lemon_tilt_rad", tilt},
               {"lemon_on_plate", on_plate},
               {"lemon_touched_by_robot", lemon_touched},
               {"plate_touched_by_robot", plate_touched},
               {"lemon_grasped", grasped},
               {"gripper_openings", openings},
               {"grippers_open", open},
               {"plate_covered_share", covered},
               {"plate_uncovered", uncovered}};
  return c;
}

// ---- the scripted oracle ----

namespace {

class HiddenPlateOracle : public Oracle {
 public:
  HiddenPlateOracle(const HiddenPlateTask& task, SimRobot& robot) : task_(task), robot_(robot) {
    const double lemon_y = robot_.body("lemon").pose.position.y();
    // The lemon's arm is the one on its side; the other drags the towel away to its own side.
    const auto& arms = robot_.profile().arms;
    lemon_arm_ = 0;
    for (std::size_t a = 0; a < arms.size(); ++a)
      if ((arms[a].base_in_world.position.head<2>() - robot_.body("lemon").pose.position.head<2>())
              .norm() <
          (arms[static_cast<std::size_t>(lemon_arm_)].base_in_world.position.head<2>() -
           robot_.body("lemon").pose.position.head<2>())
              .norm())
        lemon_arm_ = static_cast<int>(a);
    towel_arm_ = arms.size() > 1 ? 1 - lemon_arm_ : lemon_arm_;
    side_ = lemon_y >= 0 ? 1.0 : -1.0;
    for (const auto& arm : robot.arm_names())
      pad_below_tcp_.push_back(pad_reach_below_tcp(robot, arm));
  }

  std::string next_reply() override {
    switch (phase_) {
      case Phase::towel_approach:
        return towel_approach();
      case Phase::towel_open:
        phase_ = Phase::towel_descend;
        return gripper(towel_arm_, kTowelPregrasp, "open above the towel");
      case Phase::towel_descend:
        phase_ = Phase::towel_close;
        return move(towel_arm_, {{node_.x(), node_.y(), node_.z(), yaw_}},
                    "lower the fingers around a fold of the towel");
      case Phase::towel_close:
        phase_ = Phase::towel_aside;
        return gripper(towel_arm_, 0.0, "pinch the towel");
      case Phase::towel_aside:
        return towel_aside();
      case Phase::towel_release:
        phase_ = Phase::towel_retreat;
        return gripper(towel_arm_, kTowelPregrasp, "let go of the towel beside the plate");
      case Phase::towel_retreat: {
        phase_ = Phase::towel_verify;
        const auto tcp = tcp_of(towel_arm_);
        return move(towel_arm_, {{tcp.x(), tcp.y(), kCruiseZ, yaw_}, park(towel_arm_)},
                    "lift clear of the towel and park");
      }
      case Phase::towel_verify:
        if (task_.covered_share(robot_) >= task_.spec().uncovered_max_share &&
            attempts_ < kTowelAttempts) {
          phase_ = Phase::towel_approach;
          return next_reply();
        }
        phase_ = Phase::lemon_approach;
        return next_reply();
      case Phase::lemon_approach:
        return lemon_approach();
      case Phase::lemon_open:
        phase_ = Phase::lemon_descend;
        return gripper(lemon_arm_, kPregrasp, "open above the lemon");
      case Phase::lemon_descend: {
        phase_ = Phase::lemon_close;
        const Eigen::Vector3d l = lemon_in_base();
        return move(lemon_arm_, {{l.x(), l.y(), l.z(), yaw_}}, "descend around the lemon");
      }
      case Phase::lemon_close:
        phase_ = Phase::lemon_carry;
        return gripper(lemon_arm_, 0.0, "grasp the lemon");
      case Phase::lemon_carry:
        return lemon_carry();
      case Phase::lemon_release:
        if (carry_refused() && !plain_carry_) {
          plain_carry_ = true;
          return lemon_carry();
        }
        phase_ = Phase::lemon_retreat;
        return gripper(lemon_arm_, kPregrasp, "the lemon rests on the pink plate; release");
      case Phase::lemon_retreat: {
        phase_ = Phase::finished;
        const auto tcp = tcp_of(lemon_arm_);
        return move(lemon_arm_, {{tcp.x(), tcp.y(), kCruiseZ, yaw_}, park(lemon_arm_)},
                    "lift clear of the lemon and park");
      }
      case Phase::finished:
        break;
    }
    return done_call("the towel is off the pink plate and the lemon rests on the plate",
                     "uncovered the plate by lifting the towel by its middle to beside it, then "
                     "carried the lemon across its narrow side");
  }

 private:
  enum class Phase {
    towel_approach,
    towel_open,
    towel_descend,
    towel_close,
    towel_aside,
    towel_release,
    towel_retreat,
    towel_verify,
    lemon_approach,
    lemon_open,
    lemon_descend,
    lemon_close,
    lemon_carry,
    lemon_release,
    lemon_retreat,
    finished
  };
  const HiddenPlateTask& task_;
  SimRobot& robot_;
  int lemon_arm_ = 0, towel_arm_ = 1;
  double side_ = 1.0;  //!< the lemon's side of the table (sign of y); the towel goes the other way
  std::vector<double> pad_below_tcp_;
  Phase phase_ = Phase::towel_approach;
  int attempts_ = 0, lemon_retries_ = 0;
  int node_index_ = -1;
  Eigen::Vector3d node_ = Eigen::Vector3d::Zero();  //!< the pinched node, in the towel arm's base
  double yaw_ = 0.0;
  bool plain_carry_ = false;

  const robot::ArmMount& arm(int a) const {
    return robot_.profile().arms[static_cast<std::size_t>(a)];
  }
  Eigen::Vector3d in_base(int a, const Eigen::Vector3d& world) const {
    return arm(a).base_in_world.inverse().transform(world);
  }
  Eigen::Vector3d tcp_of(int a) {
    return robot_.measure()[static_cast<std::size_t>(a)].tcp.position;
  }
  double grasp_z(int a, double want) const {
    return std::max(want, pad_below_tcp_[static_cast<std::size_t>(a)] + kPadClearance);
  }
  // Tool down over the arm's own side of the table, clear of the middle.
  Eigen::Vector4d park(int a) const {
    const Eigen::Vector3d b = arm(a).base_in_world.position;
    const double out = b.y() >= 0 ? 1.0 : -1.0;
    const Eigen::Vector3d p = in_base(a, {b.x() + 0.22, b.y() + out * 0.05, 0.15});
    return {p.x(), p.y(), p.z(), 0.0};
  }
  std::string move(int a, const std::vector<Eigen::Vector4d>& poses, const std::string& note) {
    return single_arm_move_call(robot_.arm_names(), a, poses, note);
  }
  std::string gripper(int a, double opening, const std::string& note) {
    return single_arm_gripper_call(robot_.arm_names(), a, opening, note);
  }
  // From home (high) to the park pose first, else up to cruise height.
  void lead_in(int a, std::vector<Eigen::Vector4d>& path) {
    const auto tcp = tcp_of(a);
    if (tcp.z() > 0.25)
      path.push_back(park(a));
    else if (tcp.z() < kCruiseZ - 0.01)
      path.push_back({tcp.x(), tcp.y(), kCruiseZ, yaw_});
  }

  std::string towel_approach() {
    ++attempts_;
    const auto& spec = task_.spec();
    const auto plate = robot_.body("plate").pose.position;
    const double top = plate.z() + spec.plate_height_m;
    const auto nodes = cloth_nodes(robot_, spec.towel);
    // The node nearest the plate's centre: lifted there, the towel hangs on both sides of it,
    // short enough to clear the plate (dragged by an edge, it wrapped round the far rim).
    double best = 1e9;
    for (std::size_t i = 0; i < nodes.size(); ++i) {
      const double d = (nodes[i] - plate).head<2>().norm();
      if (d < best) {
        best = d;
        node_index_ = static_cast<int>(i);
      }
    }
    const Eigen::Vector3d n = nodes[static_cast<std::size_t>(node_index_)];
    node_ = in_base(towel_arm_, n);
    // The pads' lower edge clears the plate's top (or the table) by the usual clearance.
    node_.z() = grasp_z(towel_arm_, 0.0) + (n.z() > top ? top : 0.0);
    yaw_ = std::atan2(node_.y(), node_.x());
    std::vector<Eigen::Vector4d> path;
    lead_in(towel_arm_, path);
    path.push_back({node_.x(), node_.y(), kCruiseZ, yaw_});
    phase_ = Phase::towel_open;
    return move(towel_arm_, path, "above the towel's middle, over the hidden plate");
  }

  // The towel between the towel arm's fingers: each finger touches some node (one node, or a
  // fold of two; privileged contacts).
  bool pinched() const {
    const auto& t = task_.spec().towel;
    const std::string arm = robot_.arm_names()[static_cast<std::size_t>(towel_arm_)];
    bool a = false, b = false;
    for (int i = 0; i < t.count; ++i)
      for (int j = 0; j < t.count; ++j)
        for (const auto& c : robot_.contacts_of(cloth_node_name(t, i, j))) {
          a = a || c == arm + "_finger_a";
          b = b || c == arm + "_finger_b";
        }
    return a && b;
  }

  // Lift the towel by its middle on a slant to beside the plate, on the towel arm's side, and
  // lower it there: it hangs on both sides of the fingers, short enough to clear the plate.
  // (Dragged by an edge it wrapped round the far rim and stretched; straight up from the plate
  // the wrist met its joint limits.)
  std::string towel_aside() {
    if (!pinched()) {
      // Lift and park before the next attempt (or the lemon): the arm must not stay low there.
      phase_ = Phase::towel_retreat;
      return gripper(towel_arm_, kTowelPregrasp, "missed the towel; open");
    }
    const auto plate = robot_.body("plate").pose.position;
    const Eigen::Vector3d drop =
        in_base(towel_arm_, {plate.x() - 0.03, plate.y() - side_ * kTowelAside, 0.0});
    phase_ = Phase::towel_release;
    return move(towel_arm_,
                {{drop.x(), drop.y(), kTowelLiftZ, yaw_}, {drop.x(), drop.y(), kTowelDropZ, yaw_}},
                "carry the towel beside the plate and lower it onto the table");
  }

  Eigen::Vector3d lemon_in_base() const {
    const auto l = robot_.body("lemon").pose.position;
    return in_base(lemon_arm_,
                   {l.x(), l.y(), grasp_z(lemon_arm_, task_.spec().lemon_grasp_height_m)});
  }

  std::string lemon_approach() {
    const auto lemon = robot_.body("lemon").pose;
    const Eigen::Vector3d l = lemon_in_base();
    const double base_yaw = block_yaw(arm(lemon_arm_).base_in_world.orientation);
    // Close across the lemon's narrow side (its body y), the equivalent yaw nearest the azimuth.
    const double az = std::atan2(l.y(), l.x());
    yaw_ = az + wrap_half(block_yaw(lemon.orientation) - base_yaw - az);
    std::vector<Eigen::Vector4d> path;
    lead_in(lemon_arm_, path);
    path.push_back({l.x(), l.y(), kCruiseZ, yaw_});
    phase_ = Phase::lemon_open;
    return move(lemon_arm_, path, "above the lemon, fingers across it");
  }

  // Where the lemon goes: the plate's centre, or toward the arm when the centre is out of reach.
  Eigen::Vector3d place_in_base() const {
    const auto& s = task_.spec();
    const auto plate = robot_.body("plate").pose.position;
    const Eigen::Vector2d base = arm(lemon_arm_).base_in_world.position.head<2>();
    Eigen::Vector2d p = plate.head<2>();
    const Eigen::Vector2d to_base = base - p;
    const double shift =
        std::clamp(to_base.norm() - kReach, 0.0, s.plate_radius_m - s.edge_margin_m - 0.015);
    p += shift * to_base.normalized();
    return in_base(
        lemon_arm_,
        {p.x(), p.y(), plate.z() + s.plate_height_m + grasp_z(lemon_arm_, s.lemon_grasp_height_m)});
  }

  std::string lemon_carry() {
    if (robot_.measure()[static_cast<std::size_t>(lemon_arm_)].gripper_normalized < kHeldMin) {
      if (++lemon_retries_ > 3) return give_up_call("the gripper kept missing the lemon");
      phase_ = Phase::lemon_approach;
      return gripper(lemon_arm_, kPregrasp, "missed the lemon; open and retry");
    }
    const auto tcp = tcp_of(lemon_arm_);
    const Eigen::Vector3d t = place_in_base();
    const double yaw = plain_carry_ ? std::atan2(t.y(), t.x()) : yaw_;
    phase_ = Phase::lemon_release;
    std::vector<Eigen::Vector4d> path = {{tcp.x(), tcp.y(), kCruiseZ, yaw_},
                                         {t.x(), t.y(), kCruiseZ, yaw},
                                         {t.x(), t.y(), t.z() + kPlaceDrop, yaw}};
    yaw_ = yaw;
    return move(lemon_arm_, path, "carry the lemon over the pink plate and lower it onto it");
  }

  // A carry the planner refused leaves the lemon in the fingers away from the plate: carry it
  // again at the target's azimuth before releasing.
  bool carry_refused() {
    const Eigen::Vector3d t = place_in_base();
    return (tcp_of(lemon_arm_).head<2>() - t.head<2>()).norm() > 0.015;
  }
};

}  // namespace

std::unique_ptr<Oracle> HiddenPlateTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<HiddenPlateOracle>(*this, robot);
}

std::unique_ptr<Task> make_hidden_plate(const json& spec, TaskInfo info) {
  return std::make_unique<HiddenPlateTask>(spec, std::move(info));
}

}  // namespace gptpolicy::sim::tasks
