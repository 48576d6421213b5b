#include "gptpolicy/sim/tasks/unscrew_bottle_cap.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

constexpr double kTwoPi = 2.0 * M_PI;
constexpr const char* kWeld = "cap_on_thread";
constexpr const char* kTurnJoint = "cap_thread_turn";
constexpr const char* kTableTop = "table_top";  //!< the plane the cap and bottle rest on

// Whether a point is above the scene's table box (assets/scenes: geom "table") in x and y: the
// plane they rest on is unbounded, the table is not.
bool over_table(const SimRobot& robot, const Eigen::Vector3d& p) {
  const mjModel* m = robot.model();
  const int g = mj_name2id(m, mjOBJ_GEOM, "table");
  if (g < 0) return true;
  const mjData* d = const_cast<SimRobot&>(robot).data();
  return std::abs(p.x() - d->geom_xpos[3 * g]) <= m->geom_size[3 * g] &&
         std::abs(p.y() - d->geom_xpos[3 * g + 1]) <= m->geom_size[3 * g + 1];
}

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(9);
  ss << v;
  return ss.str();
}

int id_of(const mjModel* m, mjtObj type, const char* name) {
  const int id = mj_name2id(m, type, name);
  if (id < 0) throw std::runtime_error(std::string("bottle_cap: the scene has no ") + name);
  return id;
}

// The tilt (rad) of a body's z axis from the world vertical.
double tilt_of(const Eigen::Quaterniond& q) {
  return std::acos(std::clamp((q * Eigen::Vector3d::UnitZ()).z(), -1.0, 1.0));
}

class UnscrewCapOracle : public Oracle {
 public:
  UnscrewCapOracle(const UnscrewBottleCapTask& task, SimRobot& robot, const json& params)
      : task_(task), robot_(robot) {
    const auto get = [&](const char* key, double fallback) {
      return oracle_param(params, key, fallback);
    };
    stroke_ = get("stroke_rad", 2.6);
    center_offset_ = get("stroke_center_offset_rad", 0.0);
    max_twists_ = static_cast<int>(get("max_twists", 12));
    const auto b = robot_.body("bottle").pose.position;
    arm_ = (b.y() >= 0.0 || robot_.profile().arms.size() < 2) ? 0 : 1;
    side_ = arm_ == 0 ? 1.0 : -1.0;
    // Grasp high enough that the pads end level with the cap's bottom: they reach past the
    // TCP further than the cap's half height, and would otherwise meet the table first.
    grasp_lift_ = std::max(kGraspLift, pad_reach_below_tcp(robot_, robot_.arm_names()[arm_]) -
                                           task_.spec().cap_half_height - 0.001);
    planned_ = static_cast<int>(std::ceil(task_.spec().thread_end_rad() / stroke_));
  }

  std::string next_reply() override {
    const auto& s = task_.spec();
    const auto tcp = robot_.measure()[static_cast<size_t>(arm_)].tcp.position;
    const Eigen::Vector3d cap = in_base(robot_.body("cap").pose.position);
    switch (phase_) {
      case Phase::approach: {
        const double phi = std::atan2(cap.y(), cap.x());
        // The gripper is symmetric under a half turn: centre the stroke on the wrist's range.
        start_yaw_ = phi + center_offset_ - stroke_ / 2;
        phase_ = Phase::open;
        return move({{cap.x(), cap.y(), cap.z() + 0.02, start_yaw_}}, "move above the bottle cap");
      }
      case Phase::open:
        phase_ = Phase::descend;
        return gripper(0.8, "open the gripper above the cap");
      case Phase::descend:
        phase_ = Phase::grasp;
        return move({{cap.x(), cap.y(), cap.z() + grasp_lift_, start_yaw_}},
                    "lower the fingers around the cap");
      case Phase::grasp:
        phase_ = Phase::twist;
        return gripper(0.0, "grasp the cap for twist " + std::to_string(twists_ + 1) +
                                " of about " + std::to_string(planned_));
      case Phase::twist: {
        if (robot_.measure()[static_cast<size_t>(arm_)].gripper_normalized < 0.1) {
          // Closed on nothing: open and come down on the cap again.
          if (++misses_ > 3) return finish("the gripper kept missing the cap");
          phase_ = Phase::descend;
          return gripper(0.8, "missed the cap; open and try again");
        }
        ++twists_;
        std::vector<Eigen::Vector4d> path;
        const int n = 4;
        for (int i = 1; i <= n; ++i) {
          const double a = stroke_ * i / n;
          // Follow the thread's rise so the fingers do not drag the cap down.
          path.push_back({tcp.x(), tcp.y(), tcp.z() + s.pitch_m * a / kTwoPi, start_yaw_ + a});
        }
        phase_ = Phase::let_go;
        return move(path, "twist " + std::to_string(twists_) + " of about " +
                              std::to_string(planned_) + ": turn the cap counter-clockwise");
      }
      case Phase::let_go:
        if (!UnscrewBottleCapTask::cap_on_thread(robot_)) {
          phase_ = Phase::carry;
          return move({{tcp.x(), tcp.y(), tcp.z() + kLift, start_yaw_ + stroke_}},
                      "the thread has run out; lift the cap off the bottle");
        }
        if (twists_ >= max_twists_) return finish("the cap did not come off");
        phase_ = Phase::turn_back;
        return gripper(0.8, "let go of the cap");
      case Phase::turn_back:
        phase_ = Phase::grasp;
        return move({{cap.x(), cap.y(), cap.z() + grasp_lift_, start_yaw_}},
                    "turn the wrist back around the cap");
      case Phase::carry: {
        const Eigen::Vector3d b = robot_.body("bottle").pose.position;
        // Never drag the cap sideways through the neck: it must be above it first.
        const double clearance =
            robot_.body("cap").pose.position.z() - s.cap_half_height - (b.z() + s.neck_top_z());
        if (clearance < 0.012) {
          if (++lifts_ > 2) return finish("the cap could not be lifted clear of the bottle");
          return move({{tcp.x(), tcp.y(), tcp.z() + 0.012, start_yaw_ + stroke_}},
                      "lift the cap a little higher off the bottle");
        }
        // Set down 2 mm above the table, the pads level with the cap's bottom: released from
        // higher the cap was flung and rolled (seed 9).
        const Eigen::Vector3d place_world(b.x() + place_dx_, b.y() + side_ * place_dy_,
                                          s.cap_half_height + grasp_lift_ + 0.002);
        const Eigen::Vector3d p = in_base(place_world);
        phase_ = Phase::release;
        return move({{p.x(), p.y(), tcp.z(), start_yaw_ + stroke_},
                     {p.x(), p.y(), p.z(), start_yaw_ + stroke_}},
                    "put the cap down on the table beside the bottle");
      }
      case Phase::release:
        phase_ = Phase::retreat;
        return gripper(0.8, "release the cap");
      case Phase::retreat: {
        phase_ = Phase::finished;
        // Straight up above the bottle's top first: a park swept at cap height knocked the
        // bottle off the table (seed 9).
        const Eigen::Vector3d b = robot_.body("bottle").pose.position;
        const double safe_z =
            std::max(tcp.z() + 0.05, in_base({b.x(), b.y(), b.z() + s.neck_top_z() + 0.08}).z());
        return move({{tcp.x(), tcp.y(), safe_z, start_yaw_ + stroke_},
                     {0.3, 0.0, std::max(0.15, safe_z), 0.0}},
                    "lift clear and park");
      }
      case Phase::finished:
        break;
    }
    return finish("");
  }

 private:
  enum class Phase {
    approach,
    open,
    descend,
    grasp,
    twist,
    let_go,
    turn_back,
    carry,
    release,
    retreat,
    finished
  };
  static constexpr double kGraspLift = 0.002;  //!< least TCP height above the cap's centre
  double grasp_lift_ = kGraspLift;             //!< TCP above the cap's centre at a grasp
  static constexpr double kLift = 0.025;       //!< the cap's bottom then clears the neck by ~3 cm
  static constexpr double place_dx_ = -0.09, place_dy_ = 0.05;
  const UnscrewBottleCapTask& task_;
  SimRobot& robot_;
  int arm_ = 0;
  double side_ = 1.0;
  double stroke_ = 2.6, center_offset_ = 0.0, start_yaw_ = 0.0;
  int max_twists_ = 12, planned_ = 6, twists_ = 0, misses_ = 0, lifts_ = 0;
  Phase phase_ = Phase::approach;

  Eigen::Vector3d in_base(const Eigen::Vector3d& world) const {
    return robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world.inverse().transform(
        world);
  }

  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) const {
    return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
  }

  std::string gripper(double opening, const std::string& note) const {
    return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
  }

  std::string finish(const std::string& problem) {
    phase_ = Phase::finished;
    if (!problem.empty()) return give_up_call(problem);
    return done_call("the cap is off the bottle and on the table; the bottle stands",
                     "unscrewed in " + std::to_string(twists_) +
                         " twists with regrasps, the bottle held by its weight");
  }
};

}  // namespace

UnscrewBottleCapTask::UnscrewBottleCapTask(const json& spec, TaskInfo info)
    : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    auto& s = spec_;
    const json &bottle = r.object(spec, "", "bottle"), &cap = r.object(spec, "", "cap"),
               &thread = r.object(spec, "", "thread"), &place = r.object(spec, "", "placement"),
               &rule = r.object(spec, "", "success");
    for (auto [key, value] : {std::pair{"radius_m", &s.bottle_radius},
                              {"height_m", &s.bottle_height},
                              {"mass_kg", &s.bottle_mass},
                              {"neck_radius_m", &s.neck_radius},
                              {"neck_height_m", &s.neck_height},
                              {"shoulder_radius_m", &s.shoulder_radius},
                              {"shoulder_height_m", &s.shoulder_height}})
      *value = r.number_or(bottle, "bottle.", key, *value);
    for (auto [key, value] : {std::pair{"radius_m", &s.cap_radius},
                              {"half_height_m", &s.cap_half_height},
                              {"mass_kg", &s.cap_mass},
                              {"seated_gap_m", &s.cap_gap_m}})
      *value = r.number_or(cap, "cap.", key, *value);
    for (auto [key, value] : {std::pair{"pitch_m", &s.pitch_m},
                              {"turns", &s.turns},
                              {"frictionloss_nm", &s.frictionloss_nm},
                              {"damping_nms", &s.damping_nms},
                              {"end_tolerance_rad", &s.thread_end_tolerance_rad}})
      *value = r.number_or(thread, "thread.", key, *value);
    for (auto [key, value] : {std::pair{"x_low_m", &s.x_low},
                              {"x_high_m", &s.x_high},
                              {"y_abs_low_m", &s.y_abs_low},
                              {"y_abs_high_m", &s.y_abs_high}})
      *value = r.number_or(place, "placement.", key, *value);
    for (auto [key, value] : {std::pair{"separation_min_m", &s.separation_min_m},
                              {"bottle_tilt_max_rad", &s.bottle_tilt_max_rad},
                              {"bottle_rest_height_tolerance_m", &s.bottle_rest_height_tolerance_m},
                              {"cap_rest_height_tolerance_m", &s.cap_rest_height_tolerance_m}})
      *value = r.number_or(rule, "success.", key, *value);
    r.field = "bottle";
    for (double v : {s.bottle_radius, s.bottle_height, s.bottle_mass, s.neck_radius, s.neck_height,
                     s.shoulder_radius, s.shoulder_height, s.cap_radius, s.cap_half_height,
                     s.cap_mass, s.pitch_m, s.turns})
      if (v <= 0.0) throw std::runtime_error("sizes, masses, pitch and turns must be positive");
    r.field = "cap.radius_m";
    if (s.cap_radius <= s.neck_radius) throw std::runtime_error("must exceed the neck's radius");
    r.field = "placement";
    if (s.x_low > s.x_high || s.y_abs_low > s.y_abs_high)
      throw std::runtime_error("needs low <= high");
    r.field = "oracle";
    oracle_ = spec.contains("oracle") ? spec["oracle"] : json::object();
    if (!oracle_.is_object()) throw std::runtime_error("is not an object");
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string UnscrewBottleCapTask::objects_xml() const {
  const auto& s = spec_;
  const double shoulder_z = s.bottle_height + s.shoulder_height / 2;
  const double neck_z = s.bottle_height + s.shoulder_height + s.neck_height / 2;
  const double k = s.pitch_m / kTwoPi;  // rise per radian
  std::string x;
  // The bottle: frame at its base centre; the label and the cap's stripe show turns on camera.
  x += "<body name=\"bottle\" pos=\"0.35 0 0\"><freejoint name=\"bottle\"/>";
  x += "<geom name=\"bottle_body\" type=\"cylinder\" size=\"" + num(s.bottle_radius) + " " +
       num(s.bottle_height / 2) + "\" pos=\"0 0 " + num(s.bottle_height / 2) + "\" mass=\"" +
       num(s.bottle_mass * 0.95) +
       "\" rgba=\"0.55 0.8 0.9 1\" friction=\"1 0.02 0.002\" condim=\"4\"/>";
  x += "<geom name=\"bottle_label\" type=\"box\" size=\"0.004 0.018 0.025\" pos=\"" +
       num(s.bottle_radius) + " 0 " + num(s.bottle_height / 2) +
       "\" rgba=\"0.9 0.25 0.2 1\" contype=\"0\" conaffinity=\"0\" mass=\"0.001\"/>";
  x += "<geom name=\"bottle_shoulder\" type=\"cylinder\" size=\"" + num(s.shoulder_radius) + " " +
       num(s.shoulder_height / 2) + "\" pos=\"0 0 " + num(shoulder_z) + "\" mass=\"" +
       num(s.bottle_mass * 0.03) + "\" rgba=\"0.55 0.8 0.9 1\"/>";
  x += "<geom name=\"bottle_neck\" type=\"cylinder\" size=\"" + num(s.neck_radius) + " " +
       num(s.neck_height / 2) + "\" pos=\"0 0 " + num(neck_z) + "\" mass=\"" +
       num(s.bottle_mass * 0.02) + "\" rgba=\"0.85 0.9 0.95 1\"/>";
  // The thread: a massless-looking nut on the bottle axis; rise = pitch * turns (equality below).
  x += "<body name=\"cap_nut\" pos=\"0 0 " + num(s.seated_cap_z()) + "\">";
  x += "<inertial pos=\"0 0 0\" mass=\"0.01\" diaginertia=\"2e-6 2e-6 2e-6\"/>";
  x += "<joint name=\"cap_thread_turn\" type=\"hinge\" axis=\"0 0 1\" range=\"0 " +
       num(s.thread_end_rad()) + "\" damping=\"" + num(s.damping_nms) + "\" frictionloss=\"" +
       num(s.frictionloss_nm) + "\" armature=\"1e-4\"/>";
  x += "<joint name=\"cap_thread_rise\" type=\"slide\" axis=\"0 0 1\" armature=\"1e-2\"/>";
  x += "</body></body>\n";
  x += "<body name=\"cap\" pos=\"0.35 0 " + num(s.seated_cap_z()) + "\"><freejoint name=\"cap\"/>";
  x += "<geom name=\"cap\" type=\"cylinder\" size=\"" + num(s.cap_radius) + " " +
       num(s.cap_half_height) + "\" mass=\"" + num(s.cap_mass) +
       "\" rgba=\"0.95 0.95 0.95 1\" friction=\"1 0.02 0.002\" condim=\"4\"/>";
  x += "<geom name=\"cap_stripe\" type=\"box\" size=\"" + num(s.cap_radius * 0.9) +
       " 0.003 0.0005\" pos=\"0 0 " + num(s.cap_half_height) +
       "\" rgba=\"0.15 0.3 0.8 1\" contype=\"0\" conaffinity=\"0\" mass=\"0.0001\"/>";
  x += "</body>\n";
  // MuJoCo accepts several worldbody sections: close this one for the cap's constraints.
  // Multi-point convex contact: MuJoCo's cylinder-on-box contact is one point otherwise, and the
  // cap and bottle rock, sink and creep on their flat faces (seed 9 flung the cap).
  x += "</worldbody><option><flag multiccd=\"enable\"/></option><equality>";
  x += "<weld name=\"" + std::string(kWeld) +
       "\" body1=\"cap\" body2=\"cap_nut\" relpose=\"0 0 0 1 0 0 0\" solref=\"0.005 1\"/>";
  // Written as turn = rise / k: with the small k on the other side MuJoCo's soft equality barely
  // holds the slide (measured: a 6 N pull ran it off by metres).
  x += "<joint name=\"cap_thread\" joint1=\"cap_thread_turn\" joint2=\"cap_thread_rise\" "
       "polycoef=\"0 " +
       num(1.0 / k) + " 0 0 0\"/>";
  x += "</equality><contact><exclude body1=\"cap\" body2=\"world\"/>"
       "<exclude body1=\"bottle\" body2=\"world\"/></contact><worldbody>\n";
  // The table's top as a plane for the cap and the bottle (the exclusions above keep them off
  // the box): MuJoCo 2.2.2's convex collision of a small cylinder with the large table box gave
  // horizontal normals and let the cap sink 14 mm into it (measured, ARX X5 seed 7); a plane's
  // collision with a cylinder is exact.
  x += "<body name=\"" + std::string(kTableTop) + "\" pos=\"0.3 0 0\"><geom name=\"" + kTableTop +
       "\" type=\"plane\" "
       "size=\"0.45 0.65 0.01\" rgba=\"0 0 0 0\" friction=\"0.8 0.01 0.001\"/></body>\n";
  return x;
}

double UnscrewBottleCapTask::turns_unscrewed(const SimRobot& robot) {
  const mjModel* m = robot.model();
  const int j = id_of(m, mjOBJ_JOINT, kTurnJoint);
  return const_cast<SimRobot&>(robot).data()->qpos[m->jnt_qposadr[j]] / kTwoPi;
}

bool UnscrewBottleCapTask::cap_on_thread(const SimRobot& robot) {
  const mjModel* m = robot.model();
  return m->eq_active[id_of(m, mjOBJ_EQUALITY, kWeld)] != 0;
}

void UnscrewBottleCapTask::set_cap_on_thread(SimRobot& robot, bool on) {
  const mjModel* m = robot.model();
  const int e = id_of(m, mjOBJ_EQUALITY, kWeld);
  // MuJoCo 2.2.2 has the switch only in mjModel; this robot compiled its own (sim_robot.cpp).
  const_cast<mjModel*>(m)->eq_active[e] = on ? 1 : 0;
}

void UnscrewBottleCapTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  set_cap_on_thread(robot, true);
  const auto& s = spec_;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(s.x_low, s.x_high), uy(s.y_abs_low, s.y_abs_high),
      uyaw(-M_PI, M_PI);
  const double side = (rng() & 1u) ? 1.0 : -1.0;
  geometry::Pose bottle;
  bottle.position = {ux(rng), side * uy(rng), 1e-4};
  bottle.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()));
  robot.set_body_pose("bottle", bottle);  // the nut (thread at 0) follows; mj_forward ran
  robot.set_body_pose("cap", robot.body("cap_nut").pose);
  const double end = s.thread_end_rad() - s.thread_end_tolerance_rad;
  robot.set_task_monitor([end](SimRobot& r) {
    const double turns = turns_unscrewed(r);
    auto& marks = r.task_marks();
    marks["max_turns"] = std::max(marks["max_turns"], turns);
    if (cap_on_thread(r) && turns * kTwoPi >= end) {
      set_cap_on_thread(r, false);  // the thread has run out: the cap is free
      marks["thread_released_at_s"] = r.now();
    }
  });
  robot.hold(0.3);  // the bottle settles on the table
}

TaskCheck UnscrewBottleCapTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  TaskCheck c;
  c.has_criterion = true;
  const double turns = turns_unscrewed(robot);
  const bool released = !cap_on_thread(robot);
  const auto bottle = robot.body("bottle").pose;
  const auto cap = robot.body("cap").pose;
  const Eigen::Vector3d axis = bottle.orientation * Eigen::Vector3d::UnitZ();
  // The cap's distance from the bottle's axis line, measured horizontally at the neck top.
  const Eigen::Vector3d neck_top = bottle.transform({0, 0, s.neck_top_z()});
  const double separation = (cap.position - neck_top).head<2>().norm();
  bool touching = false, held = false;  // the world body is the table (and the floor)
  for (const auto& other : robot.contacts_of("cap")) {
    touching = touching || other == "bottle";
    held = held || (other != "bottle" && other != "world" && other != kTableTop);
  }
  // On the table, not the floor: upright its centre is a half height above the top, on its side
  // a radius.
  const double cap_height = cap.position.z();
  const bool cap_on_table =
      over_table(robot, cap.position) &&
      cap_height >= std::min(s.cap_half_height, s.cap_radius) - s.cap_rest_height_tolerance_m &&
      cap_height <= std::max(s.cap_half_height, s.cap_radius) + s.cap_rest_height_tolerance_m;
  const double tilt = tilt_of(bottle.orientation);
  const double base_height = bottle.position.z();
  const bool separated = released && separation >= s.separation_min_m && !touching;
  const bool upright = tilt <= s.bottle_tilt_max_rad;
  const bool on_table = over_table(robot, bottle.position) &&
                        std::abs(base_height) <= s.bottle_rest_height_tolerance_m;
  c.success = separated && cap_on_table && !held && upright && on_table;
  const double unwound = std::clamp(turns / s.turns, 0.0, 1.0);
  c.progress = c.success ? 1.0 : std::min(0.9 * unwound + (separated ? 0.1 : 0.0), 1.0 - 1e-9);
  c.details = {{"turns_unscrewed", turns},       {"turns_needed", s.turns},
               {"thread_released", released},    {"cap_separation_m", separation},
               {"cap_touches_bottle", touching}, {"cap_height_m", cap_height},
               {"cap_on_table", cap_on_table},   {"cap_held", held},
               {"cap_separated", separated},     {"bottle_tilt_rad", tilt},
               {"bottle_axis_z", axis.z()},      {"bottle_base_height_m", base_height},
               {"bottle_upright", upright},      {"bottle_on_table", on_table}};
  return c;
}

std::unique_ptr<Oracle> UnscrewBottleCapTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<UnscrewCapOracle>(*this, robot, oracle_);
}

std::unique_ptr<Task> make_unscrew_bottle_cap(const json& spec, TaskInfo info) {
  return std::make_unique<UnscrewBottleCapTask>(spec, std::move(info));
}

}  // namespace gptpolicy::sim::tasks
