#include "gptpolicy/sim/tasks/movable_exploration.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"
#include "gptpolicy/sim/task_support.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

const char* const kBodies[] = {"bottle", "box_a", "box_b", "basket", "strawberry"};

std::string box_xml(const std::string& name, const Eigen::Vector3d& half, double mass,
                    const char* rgba) {
  return "<body name=\"" + name + "\" pos=\"1.1 0 0.85\"><freejoint name=\"" + name +
         "\"/><geom name=\"" + name + "\" type=\"box\" size=\"" + numbers(half.data(), 3) +
         "\" rgba=\"" + rgba + "\" mass=\"" + numbers(&mass, 1) +
         "\" friction=\"0.8 0.01 0.001\"/></body>\n";
}

std::string geom(const std::string& name, const char* type, const Eigen::Vector3d& size,
                 const Eigen::Vector3d& pos, const char* rgba, double mass) {
  return "<geom name=\"" + name + "\" type=\"" + type + "\" size=\"" + numbers(size.data(), 3) +
         "\" pos=\"" + numbers(pos.data(), 3) + "\" rgba=\"" + rgba + "\" mass=\"" +
         numbers(&mass, 1) + "\"/>";
}

}  // namespace

MovableExplorationTask::MovableExplorationTask(const json& spec, TaskInfo info)
    : Task(std::move(info), true) {
  TaskSpecReader r;
  auto& s = spec_;
  try {
    const json& layout = r.object(spec, "", "layout");
    for (auto [key, value] : {std::pair{"box_x", &s.box_x},
                              {"box_a_abs_y", &s.box_a_abs_y},
                              {"box_b_abs_y", &s.box_b_abs_y},
                              {"bottle_x", &s.bottle_x},
                              {"bottle_abs_y", &s.bottle_abs_y},
                              {"bottle_yaw", &s.bottle_yaw},
                              {"basket_x", &s.basket_x},
                              {"basket_abs_y", &s.basket_abs_y},
                              {"basket_yaw", &s.basket_yaw}})
      *value = r.range(layout, "layout.", key);
    const json& o = r.object(spec, "", "objects");
    s.box_half = r.numbers(o, "objects.", "box_half_extents_m", 3);
    if (!(s.box_half.array() > 0).all()) throw std::runtime_error("holds a size that is not positive");
    s.box_mass_kg = r.positive(o, "objects.", "box_mass_kg");
    s.bottle_radius_m = r.positive(o, "objects.", "bottle_radius_m");
    s.bottle_half_length_m = r.positive(o, "objects.", "bottle_half_length_m");
    s.bottle_mass_kg = r.positive(o, "objects.", "bottle_mass_kg");
    s.bottle_grasp_height_m = r.positive(o, "objects.", "bottle_grasp_height_m");
    s.basket_inner_half = r.numbers(o, "objects.", "basket_inner_half_m", 2);
    if (!(s.basket_inner_half.array() > 0).all())
      throw std::runtime_error("holds a size that is not positive");
    s.basket_wall_height_m = r.positive(o, "objects.", "basket_wall_height_m");
    s.basket_wall_m = r.positive(o, "objects.", "basket_wall_m");
    s.basket_mass_kg = r.positive(o, "objects.", "basket_mass_kg");
    s.strawberry_radius_m = r.positive(o, "objects.", "strawberry_radius_m");
    const json& rule = r.object(spec, "", "success");
    s.rim_margin_m = r.positive(rule, "success.", "rim_margin_m");
    s.off_table_drop_m = r.positive(rule, "success.", "off_table_drop_m");
    s.lifted_m = r.positive(rule, "success.", "lifted_m");
    if (spec.contains("oracle")) s.oracle = r.object(spec, "", "oracle");
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string MovableExplorationTask::objects_xml() const {
  const auto& s = spec_;
  std::string xml = box_xml("box_a", s.box_half, s.box_mass_kg, "0.85 0.25 0.15 1") +
                    box_xml("box_b", s.box_half, s.box_mass_kg, "0.2 0.35 0.8 1");
  // The upright bottle, origin at the middle of its base: a flat foot (it stands; a capsule on
  // its end would topple), a capsule body, a white cap (looks only).
  const double r = s.bottle_radius_m, h = s.bottle_half_length_m;
  const double body_z = 0.01 + r + h, cap_z = body_z + h + r + 0.006;
  xml += "<body name=\"bottle\" pos=\"1.3 0 0.75\"><freejoint name=\"bottle\"/>";
  xml += "<geom name=\"bottle_foot\" type=\"box\" size=\"" + std::to_string(0.85 * r) + " " +
         std::to_string(0.85 * r) +
         " 0.01\" pos=\"0 0 0.01\" rgba=\"0.1 0.65 0.25 1\" mass=\"0.01\" friction=\"1 0.01 0.001\"/>";
  xml += "<geom name=\"bottle_body\" type=\"capsule\" size=\"" + numbers(&r, 1) + " " +
         numbers(&h, 1) + "\" pos=\"0 0 " + numbers(&body_z, 1) +
         "\" rgba=\"0.1 0.65 0.25 1\" mass=\"" + numbers(&s.bottle_mass_kg, 1) +
         "\" friction=\"1.2 0.01 0.001\" condim=\"4\"/>";
  xml += "<geom name=\"bottle_cap\" type=\"cylinder\" size=\"0.013 0.006\" pos=\"0 0 " +
         numbers(&cap_z, 1) +
         "\" rgba=\"0.95 0.95 0.95 1\" mass=\"0.002\" contype=\"0\" conaffinity=\"0\"/></body>\n";
  // The basket: a floor and four walls around the inner half extents; origin at the floor's base.
  const double w = s.basket_wall_m / 2, H = s.basket_wall_height_m;
  const Eigen::Vector2d in = s.basket_inner_half;
  const double part = s.basket_mass_kg / 5;
  const char* yellow = "0.95 0.8 0.1 1";
  xml += "<body name=\"basket\" pos=\"1.3 0 0.75\"><freejoint name=\"basket\"/>";
  xml += geom("basket_floor", "box", {in.x() + 2 * w, in.y() + 2 * w, 0.005}, {0, 0, 0.005},
              yellow, part);
  for (int sgn : {-1, 1}) {
    xml += geom(sgn > 0 ? "basket_wall_xp" : "basket_wall_xn", "box", {w, in.y() + 2 * w, H / 2},
                {sgn * (in.x() + w), 0, H / 2}, yellow, part);
    xml += geom(sgn > 0 ? "basket_wall_yp" : "basket_wall_yn", "box", {in.x(), w, H / 2},
                {0, sgn * (in.y() + w), H / 2}, yellow, part);
  }
  xml += "</body>\n";
  const double sr = s.strawberry_radius_m;
  xml += "<body name=\"strawberry\" pos=\"1.3 0 0.8\"><freejoint name=\"strawberry\"/>";
  xml += "<geom name=\"strawberry\" type=\"ellipsoid\" size=\"" + numbers(&sr, 1) + " " +
         numbers(&sr, 1) + " " + std::to_string(sr * 1.15) +
         "\" rgba=\"0.85 0.1 0.15 1\" mass=\"0.02\" friction=\"1 0.01 0.001\" condim=\"4\"/>";
  xml += "<geom type=\"cylinder\" size=\"0.012 0.004\" pos=\"0 0 " + std::to_string(sr * 1.15) +
         "\" rgba=\"0.2 0.6 0.2 1\" mass=\"0.001\" contype=\"0\" conaffinity=\"0\"/></body>\n";
  return xml;
}

void MovableExplorationTask::reset(SimRobot& robot, std::uint32_t seed) const {
  const auto& s = spec_;
  robot.reset();
  std::mt19937 rng(seed);
  const double side = std::uniform_int_distribution<int>(0, 1)(rng) ? 1.0 : -1.0;
  const double z_box = s.table_top_z + s.box_half.z() + 1e-4;
  const double box_x = uniform(rng, s.box_x);
  geometry::Pose p;
  p.position = {box_x, side * uniform(rng, s.box_a_abs_y), z_box};
  robot.set_body_pose("box_a", p);
  p.position = {box_x, side * uniform(rng, s.box_b_abs_y), z_box};
  robot.set_body_pose("box_b", p);
  geometry::Pose bottle;
  bottle.position = {uniform(rng, s.bottle_x), side * uniform(rng, s.bottle_abs_y),
                     s.table_top_z + 1e-4};
  bottle.orientation = yaw_quat(uniform(rng, s.bottle_yaw));
  robot.set_body_pose("bottle", bottle);
  geometry::Pose basket;
  basket.position = {uniform(rng, s.basket_x), side * uniform(rng, s.basket_abs_y),
                     s.table_top_z + 1e-4};
  basket.orientation = yaw_quat(uniform(rng, s.basket_yaw));
  robot.set_body_pose("basket", basket);
  // The strawberry in the basket's half towards the table's middle; the bottle's place is the
  // other half.
  geometry::Pose berry;
  berry.position = basket.position + basket.orientation * Eigen::Vector3d(0.0, -side * 0.08,
                                                                          0.011 + 1.15 * s.strawberry_radius_m);
  robot.set_body_pose("strawberry", berry);
  robot.hold(0.5);
  const double rest = robot.body("bottle").pose.position.z();
  const double lifted = s.lifted_m;
  robot.set_task_monitor([rest, lifted](SimRobot& r) {
    auto& marks = r.task_marks();
    if (marks.count("bottle_lifted")) return;
    if (r.body("bottle").pose.position.z() > rest + lifted && touched_by_arm(r, "bottle"))
      marks["bottle_lifted"] = r.now();
  });
}

TaskCheck MovableExplorationTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  TaskCheck c;
  c.has_criterion = true;
  const auto bottle = robot.body("bottle").pose;
  const auto basket = robot.body("basket").pose;
  const Eigen::Vector3d local = basket.orientation.conjugate() * (bottle.position - basket.position);
  const bool over = std::abs(local.x()) <= s.basket_inner_half.x() &&
                    std::abs(local.y()) <= s.basket_inner_half.y();
  // The bottle's origin is its base: on the basket's floor top (1 cm) within the margin.
  const bool low = local.z() >= 0.0 && local.z() <= 0.01 + s.rim_margin_m;
  const bool touched = touched_by_arm(robot, "bottle");
  json positions = json::object();
  json off = json::array();
  for (const char* name : kBodies) {
    const auto q = robot.body(name).pose.position;
    positions[name] = {q.x(), q.y(), q.z()};
    const bool on = q.z() > s.table_top_z - s.off_table_drop_m &&
                    (q.head<2>().array() >= s.table_min.array()).all() &&
                    (q.head<2>().array() <= s.table_max.array()).all();
    if (!on) off.push_back(name);
  }
  const bool lifted = robot.task_marks().count("bottle_lifted") > 0;
  c.success = over && low && !touched && off.empty();
  const int stages = static_cast<int>(lifted || over) + static_cast<int>(over);
  c.progress = c.success ? 1.0 : std::min(stages / 3.0, 1.0 - 1e-9);
  c.details = {{"positions_m", positions},
               {"bottle_in_basket_frame_m", {local.x(), local.y(), local.z()}},
               {"bottle_over_basket", over},
               {"bottle_below_rim", low},
               {"bottle_touched_by_robot", touched},
               {"bottle_lifted", lifted},
               {"knocked_off_table", off}};
  return c;
}

// ---- the scripted oracle ----

namespace {

// A level tool (tool +z along the horizontal `approach`), its jaws closing horizontally.
Eigen::Quaterniond level_tool(const Eigen::Vector3d& approach) {
  Eigen::Vector3d z(approach.x(), approach.y(), 0.0);
  z.normalize();
  const Eigen::Vector3d x(0, 0, -1);  // tool x down: the jaw axis (tool y) is horizontal
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return Eigen::Quaterniond(r);
}

class MovableExplorationOracle : public Oracle {
 public:
  MovableExplorationOracle(const MovableExplorationTask& task, SimRobot& robot)
      : task_(task), robot_(robot) {
    side_ = robot.body("bottle").pose.position.y() >= 0 ? 1.0 : -1.0;
    // Facing the table from its end on side s (heading -s y), the arm on the robot's left for
    // s = +1 (world +x, the table's far edge), on its right for s = -1: slot 0 is left.
    arm_ = side_ > 0 ? 0 : 1;
    if (robot.arm_names().size() < 2) arm_ = 0;
  }

  std::string next_reply() override {
    const auto& o = task_.spec().oracle;
    switch (phase_) {
      case Phase::look:
        phase_ = Phase::side;
        return call("turn_head", {{"pan_rad", 0.6 * side_}, {"tilt_rad", 0.4}},
                    "look past the wall of boxes");
      case Phase::side:
        phase_ = Phase::along;
        return base(0.0, side_ * oracle_param(o, "side_m", 1.2), 0.0,
                    "move sideways, clear of the table's end");
      case Phase::along:
        phase_ = Phase::turn;
        return base(oracle_param(o, "along_m", 1.08), 0.0, 0.0, "drive along beside the table");
      case Phase::turn:
        phase_ = Phase::approach;
        return base(0.0, 0.0, -side_ * M_PI / 2, "turn to face the table's end, behind the boxes");
      case Phase::approach:
        phase_ = Phase::look_down;
        return base(oracle_param(o, "approach_m", 0.25), 0.0, 0.0, "drive up to the table's end");
      case Phase::look_down:
        phase_ = Phase::pregrasp;
        return call("turn_head", {{"pan_rad", 0.0}, {"tilt_rad", 0.7}}, "look at the bottle");
      case Phase::pregrasp: {
        phase_ = Phase::reach;
        const Eigen::Vector3d g = grasp_point();
        approach_ = heading();
        const Eigen::Vector3d pre = g - oracle_param(o, "pregrasp_back_m", 0.1) * approach_;
        return move({at(pre)}, "level with the bottle, fingers open on either side of it");
      }
      case Phase::reach:
        phase_ = Phase::close;
        return move({at(grasp_point())}, "slide the fingers around the bottle");
      case Phase::close:
        phase_ = Phase::lift;
        return gripper(0.0, "grasp the bottle");
      case Phase::lift: {
        if (robot_.measure()[static_cast<std::size_t>(arm_)].gripper_normalized < 0.1) {
          if (++retries_ > 3) return give_up_call("the gripper kept missing the bottle");
          phase_ = Phase::pregrasp;
          return gripper(1.0, "missed the bottle; open and try again");
        }
        phase_ = Phase::carry;
        const Eigen::Vector3d tcp = tcp_world();
        return move({at(tcp + Eigen::Vector3d(0, 0, oracle_param(o, "lift_m", 0.12)))},
                    "lift the bottle off the table");
      }
      case Phase::carry: {
        phase_ = Phase::lower;
        const Eigen::Vector3d d = drop_point();
        return move({at({d.x(), d.y(), tcp_world().z()})}, "carry the bottle over the basket");
      }
      case Phase::lower:
        phase_ = Phase::release;
        return move({at(drop_point())}, "lower the bottle onto the basket's floor");
      case Phase::release:
        phase_ = Phase::retreat;
        return gripper(1.0, "release the bottle in the basket");
      case Phase::retreat:
        phase_ = Phase::finished;
        return move({at(tcp_world() - 0.12 * approach_)}, "draw the hand back from the bottle");
      case Phase::finished:
        break;
    }
    return done_call("the green bottle stands in the yellow basket with the strawberry",
                     "the boxes hid the bottle from the start; from the table's end it was in "
                     "the open, and a level side grasp carried it into the basket");
  }

 private:
  enum class Phase {
    look, side, along, turn, approach, look_down, pregrasp, reach, close, lift, carry, lower,
    release, retreat, finished
  };
  const MovableExplorationTask& task_;
  SimRobot& robot_;
  Phase phase_ = Phase::look;
  int arm_ = 0, retries_ = 0;
  double side_ = 1.0;
  Eigen::Vector3d approach_ = Eigen::Vector3d::UnitX();

  // The base's heading in the world, from the arm's mount (its x axis points forward).
  Eigen::Vector3d heading() const {
    const auto m = robot_.arm_mounts()[static_cast<std::size_t>(arm_)];
    Eigen::Vector3d x = m.orientation * Eigen::Vector3d::UnitX();
    x.z() = 0.0;
    return x.normalized();
  }
  Eigen::Vector3d grasp_point() const {
    const auto b = robot_.body("bottle").pose.position;
    return b + Eigen::Vector3d(0, 0, task_.spec().bottle_grasp_height_m);
  }
  Eigen::Vector3d drop_point() const {
    const auto& s = task_.spec();
    const auto k = robot_.body("basket").pose;
    // The bottle's base 1.5 cm above the basket's floor, in its half away from the strawberry.
    return k.position + k.orientation * Eigen::Vector3d(0.0, side_ * 0.06, 0.0) +
           Eigen::Vector3d(0, 0, 0.01 + 0.015 + s.bottle_grasp_height_m);
  }
  geometry::Pose at(const Eigen::Vector3d& world) const {
    geometry::Pose w;
    w.position = world;
    w.orientation = level_tool(approach_);
    return robot_.arm_mounts()[static_cast<std::size_t>(arm_)].inverse() * w;
  }
  Eigen::Vector3d tcp_world() {
    const auto m = robot_.arm_mounts()[static_cast<std::size_t>(arm_)];
    return m.transform(robot_.measure()[static_cast<std::size_t>(arm_)].tcp.position);
  }
  std::string move(const std::vector<geometry::Pose>& poses, const std::string& note) {
    return single_arm_pose_call(robot_.arm_names(), arm_, poses, note);
  }
  std::string gripper(double opening, const std::string& note) {
    return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
  }
  static std::string call(const std::string& name, json args, const std::string& note) {
    args["note"] = note;
    return json{{"name", name}, {"arguments", args}}.dump();
  }
  static std::string base(double forward, double left, double turn, const std::string& note) {
    return call("move_base", {{"forward_m", forward}, {"left_m", left}, {"turn_rad", turn}}, note);
  }
};

}  // namespace

std::unique_ptr<Oracle> MovableExplorationTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<MovableExplorationOracle>(*this, robot);
}

std::unique_ptr<Task> make_movable_exploration(const json& spec, TaskInfo info) {
  return std::make_unique<MovableExplorationTask>(spec, std::move(info));
}

}  // namespace gptpolicy::sim::tasks
