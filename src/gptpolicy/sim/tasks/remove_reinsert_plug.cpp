#include "gptpolicy/sim/tasks/remove_reinsert_plug.hpp"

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

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(9);
  ss << v;
  return ss.str();
}

std::string vec(const Eigen::VectorXd& v) {
  std::string s;
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? " " : "") + num(v[i]);
  return s;
}

std::string box(const std::string& name, const Eigen::Vector3d& pos, const Eigen::Vector3d& half,
                const Eigen::Vector4d& rgba, const std::string& extra) {
  return "<geom name=\"" + name + "\" type=\"box\" pos=\"" + vec(pos) + "\" size=\"" + vec(half) +
         "\" rgba=\"" + vec(rgba) + "\" " + extra + "/>\n";
}

// Stiff, nearly hard contacts for the plug and the socket: MuJoCo's default (20 ms) lets a light
// plug pressed with a few newtons sink millimetres into an edge and slip past the clearance.
const std::string kHardContact = "solref=\"0.004 1\" solimp=\"0.95 0.99 0.0005\"";

// Diagonal inertia of a solid box of the given half sizes.
Eigen::Vector3d box_inertia(double mass, const Eigen::Vector3d& h) {
  const Eigen::Vector3d s = 4.0 * h.cwiseProduct(h);
  return mass / 12.0 * Eigen::Vector3d(s.y() + s.z(), s.x() + s.z(), s.x() + s.y());
}

// Angle wrapped into [-pi/2, pi/2): two prongs look the same after a half turn.
double half_turn_wrap(double a) { return a - M_PI * std::round(a / M_PI); }

double wrap_pi(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// The plug relative to the strip; socket < 0 picks the nearest.
PlugState plug_state(const PlugGeometry& g, const geometry::Pose& strip, const geometry::Pose& plug,
                     int socket) {
  PlugState s;
  const geometry::Pose rel = strip.inverse() * plug;
  s.in_strip = rel.position;
  s.depth_above = rel.position.z() - g.strip_height;
  s.tip_above = 1e9;
  for (double side : {-1.0, 1.0}) {
    const Eigen::Vector3d tip = rel.transform({0.0, side * g.prong_spacing / 2, -g.prong_length});
    s.tip_above = std::min(s.tip_above, tip.z() - g.strip_height);
  }
  double best = 1e9;
  for (int i = 0; i < g.sockets; ++i) {
    const double d = (rel.position.head<2>() - g.socket_in_strip(i).head<2>()).norm();
    if (d < best) best = d, s.nearest_socket = i;
  }
  const int target = socket >= 0 ? socket : s.nearest_socket;
  s.lateral = (rel.position.head<2>() - g.socket_in_strip(target).head<2>()).norm();
  const Eigen::Vector3d x = rel.orientation * Eigen::Vector3d::UnitX();
  s.yaw_error = std::abs(half_turn_wrap(std::atan2(x.y(), x.x())));
  const double up = (rel.orientation * Eigen::Vector3d::UnitZ()).z();
  s.tilt = std::acos(std::clamp(up, -1.0, 1.0));
  return s;
}

bool is_robot_body(const std::string& name) {
  return name.rfind("left_", 0) == 0 || name.rfind("right_", 0) == 0;
}

// Both fingers of one arm on the plug.
bool grasped_by_an_arm(const SimRobot& robot) {
  const auto touching = robot.contacts_of(PlugTask::kPlug);
  const auto has = [&](const std::string& n) {
    return std::find(touching.begin(), touching.end(), n) != touching.end();
  };
  for (const auto& arm : robot.arm_names())
    if (has(arm + "_finger_a") && has(arm + "_finger_b")) return true;
  return false;
}

// Gripper and motion constants of the oracle (metres, normalized openings).
constexpr double kPregrasp = 0.8;         //!< opening before grasping the 30 mm housing
constexpr double kGraspBelowTop = 0.012;  //!< TCP this far below the housing top at the grasp
constexpr double kCruiseAbove = 0.025;  //!< TCP above the housing top when travelling (low: reach)
constexpr double kPullClear = 0.015;    //!< prong tips this far above the top face after pulling
constexpr double kHover = 0.005;        //!< prong tips above the top face at the first alignment
constexpr double kEntry = 0.0015;       //!< and at the second, from which the push starts
constexpr double kPress = 0.003;        //!< commanded this far below full depth
constexpr double kAlignLateral = 0.0007;  //!< accepted lateral error before inserting
constexpr double kAlignYaw = 0.02;
constexpr int kAlignTries = 5, kAttempts = 3, kGraspTries = 4;
const Eigen::Vector3d kPark(0.3, 0.0, 0.15);  //!< tool-down pose in an arm's base frame

}  // namespace

Eigen::Vector3d PlugGeometry::socket_in_strip(int i) const {
  return {(i - (sockets - 1) / 2.0) * socket_spacing, 0.0, strip_height};
}

PlugTask::PlugTask(const json& spec, TaskInfo info) : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    const json& strip = r.member(spec, "", "strip");
    auto& g = geometry_;
    g.strip_length = r.positive(strip, "strip.", "length_m");
    g.strip_width = r.positive(strip, "strip.", "width_m");
    g.strip_height = r.positive(strip, "strip.", "height_m");
    g.base_thickness = r.positive(strip, "strip.", "base_thickness_m");
    const double sockets = r.positive(strip, "strip.", "sockets");
    if (sockets != std::floor(sockets) || sockets > 8)
      throw std::runtime_error("is not a whole number from 1 to 8");
    g.sockets = static_cast<int>(sockets);
    g.socket_spacing = r.positive(strip, "strip.", "socket_spacing_m");
    g.hole_half = r.positive(strip, "strip.", "hole_half_width_m");
    g.strip_mass = r.positive(strip, "strip.", "mass_kg");
    g.strip_rgba = r.numbers(strip, "strip.", "rgba", 4);
    g.base_rgba = r.numbers(strip, "strip.", "base_rgba", 4);
    const json& plug = r.member(spec, "", "plug");
    g.housing_half = r.numbers(plug, "plug.", "housing_half_size", 3);
    if (g.housing_half.minCoeff() <= 0.0) throw std::runtime_error("must be positive");
    g.prong_half = r.positive(plug, "plug.", "prong_half_width_m");
    g.prong_length = r.positive(plug, "plug.", "prong_length_m");
    g.prong_spacing = r.positive(plug, "plug.", "prong_spacing_m");
    g.plug_mass = r.positive(plug, "plug.", "mass_kg");
    g.plug_rgba = r.numbers(plug, "plug.", "rgba", 4);
    g.prong_rgba = r.numbers(plug, "plug.", "prong_rgba", 4);
    // The holes must fit the prongs, stay apart and inside the strip, and be deeper than a prong.
    r.field = "plug.prong_half_width_m";
    if (g.prong_half >= g.hole_half) throw std::runtime_error("does not fit strip's holes");
    r.field = "plug.prong_spacing_m";
    if (g.prong_spacing / 2 - g.hole_half <= 0.0 ||
        g.prong_spacing / 2 + g.hole_half >= g.strip_width / 2)
      throw std::runtime_error("puts the holes into each other or out of the strip");
    r.field = "strip.socket_spacing_m";
    if (g.socket_spacing <= 2 * g.hole_half ||
        (g.sockets - 1) / 2.0 * g.socket_spacing + g.hole_half >= g.strip_length / 2)
      throw std::runtime_error("puts the sockets into each other or out of the strip");
    r.field = "strip.base_thickness_m";
    if (g.strip_height - g.base_thickness <= g.prong_length)
      throw std::runtime_error("leaves holes shallower than a prong");
    const json& placement = r.member(spec, "", "placement");
    x_range_ = r.range(placement, "placement.", "x");
    y_range_ = r.range(placement, "placement.", "y");
    yaw_range_ = r.range(placement, "placement.", "yaw");
    auto& t = thresholds_;
    for (auto [key, value] : {std::pair{"seated_depth_tolerance_m", &t.seated_depth},
                              {"socket_lateral_tolerance_m", &t.socket_lateral},
                              {"yaw_tolerance_rad", &t.yaw},
                              {"tilt_tolerance_rad", &t.tilt},
                              {"pulled_out_clearance_m", &t.pulled_out_clearance},
                              {"aligned_lateral_m", &t.aligned_lateral},
                              {"aligned_height_m", &t.aligned_height}})
      *value = r.positive(r.member(spec, "", "thresholds"), "thresholds.", key);
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string PlugTask::objects_xml() const {
  const auto& g = geometry_;
  std::string xml;
  // The strip: a dark base slab and a light top layer of boxes that leaves the prong holes open.
  const Eigen::Vector3d strip_half(g.strip_length / 2, g.strip_width / 2, g.strip_height / 2);
  xml += "<body name=\"" + std::string(kStrip) + "\" pos=\"0.35 0 0.0001\" quat=\"0.7071068 0 0 " +
         "0.7071068\"><freejoint name=\"" + kStrip + "\"/>\n<inertial pos=\"0 0 " +
         num(g.strip_height / 2) + "\" mass=\"" + num(g.strip_mass) + "\" diaginertia=\"" +
         vec(box_inertia(g.strip_mass, strip_half)) + "\"/>\n";
  const std::string wall = "friction=\"0.3 0.005 0.0001\" condim=\"3\" " + kHardContact;
  xml += box(std::string(kStrip) + "_base", {0, 0, g.base_thickness / 2},
             {g.strip_length / 2, g.strip_width / 2, g.base_thickness / 2}, g.base_rgba,
             "friction=\"0.9 0.01 0.001\" condim=\"3\"");
  const double zc = (g.base_thickness + g.strip_height) / 2;
  const double zh = (g.strip_height - g.base_thickness) / 2;
  int n = 0;
  const auto top = [&](double x0, double x1, double y0, double y1) {
    if (x1 - x0 < 1e-6 || y1 - y0 < 1e-6) return;
    xml +=
        box(std::string(kStrip) + "_top" + std::to_string(n++), {(x0 + x1) / 2, (y0 + y1) / 2, zc},
            {(x1 - x0) / 2, (y1 - y0) / 2, zh}, g.strip_rgba, wall);
  };
  const double w = g.strip_width / 2, in = g.prong_spacing / 2 - g.hole_half,
               out = g.prong_spacing / 2 + g.hole_half;
  double x = -g.strip_length / 2;
  for (int i = 0; i < g.sockets; ++i) {
    const double xs = g.socket_in_strip(i).x();
    top(x, xs - g.hole_half, -w, w);  // a full bar up to the socket's holes
    top(xs - g.hole_half, xs + g.hole_half, -w, -out);
    top(xs - g.hole_half, xs + g.hole_half, -in, in);
    top(xs - g.hole_half, xs + g.hole_half, out, w);
    x = xs + g.hole_half;
  }
  top(x, g.strip_length / 2, -w, w);
  // A red switch at the far end (visual only): the strip's ends look different.
  xml +=
      box(std::string(kStrip) + "_switch", {-g.strip_length / 2 + 0.008, 0, g.strip_height + 0.002},
          {0.004, 0.008, 0.002}, {0.85, 0.12, 0.1, 1}, "contype=\"0\" conaffinity=\"0\"");
  xml += "</body>\n";
  // The plug: origin at the centre of the housing's underside, prongs across it along its y.
  const auto& h = g.housing_half;
  xml += "<body name=\"" + std::string(kPlug) + "\" pos=\"0.35 0 0.2\"><freejoint name=\"" + kPlug +
         "\"/>\n<inertial pos=\"0 0 " + num(h.z()) + "\" mass=\"" + num(g.plug_mass) +
         "\" diaginertia=\"" + vec(box_inertia(g.plug_mass, h)) + "\"/>\n";
  xml += box(std::string(kPlug) + "_housing", {0, 0, h.z()}, h, g.plug_rgba,
             "friction=\"1 0.01 0.001\" condim=\"4\" " + kHardContact);
  for (int side : {-1, 1})
    xml += box(std::string(kPlug) + (side < 0 ? "_prong_a" : "_prong_b"),
               {0, side * g.prong_spacing / 2, -g.prong_length / 2},
               {g.prong_half, g.prong_half, g.prong_length / 2}, g.prong_rgba,
               "friction=\"0.3 0.005 0.0001\" condim=\"3\" " + kHardContact);
  xml += "</body>\n";
  return xml;
}

geometry::Pose PlugTask::strip_pose(const SimRobot& robot) const { return robot.body(kStrip).pose; }

PlugState PlugTask::state(const SimRobot& robot, int socket) const {
  return plug_state(geometry_, strip_pose(robot), robot.body(kPlug).pose, socket);
}

void PlugTask::seat_plug(SimRobot& robot, int socket, bool flipped) const {
  geometry::Pose in_strip;
  in_strip.position = geometry_.socket_in_strip(socket) + Eigen::Vector3d(0, 0, 2e-4);
  in_strip.orientation = yaw_quat(flipped ? M_PI : 0.0);
  robot.set_body_pose(kPlug, strip_pose(robot) * in_strip);
}

void PlugTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  std::mt19937 rng(seed);
  const auto draw = [&](const std::array<double, 2>& r) {
    return std::uniform_real_distribution<double>(r[0], r[1])(rng);
  };
  const double x = draw(x_range_), y = draw(y_range_), yaw = draw(yaw_range_);
  const int socket = std::uniform_int_distribution<int>(0, geometry_.sockets - 1)(rng);
  geometry::Pose strip;
  strip.position = {x, y, 1e-4};
  // Lying across the table (its length along world y), turned by the seeded yaw.
  strip.orientation = yaw_quat(M_PI / 2 + yaw);
  robot.set_body_pose(kStrip, strip);
  seat_plug(robot, socket);
  robot.hold(0.3);  // the strip and the plug come to rest
  auto& marks = robot.task_marks();
  marks["socket"] = socket;
  const auto start = robot.body(kStrip).pose.position;
  marks["strip_start_x"] = start.x();
  marks["strip_start_y"] = start.y();
  robot.set_task_monitor([g = geometry_, t = thresholds_, socket](SimRobot& r) {
    auto& m = r.task_marks();
    const PlugState s = plug_state(g, r.body(kStrip).pose, r.body(kPlug).pose, socket);
    if (!m.contains("grasped") && grasped_by_an_arm(r)) m["grasped"] = r.now();
    if (!m.contains("pulled_out") && s.tip_above >= t.pulled_out_clearance)
      m["pulled_out"] = r.now();
    if (m.contains("pulled_out") && !m.contains("aligned") && s.lateral <= t.aligned_lateral &&
        s.yaw_error <= t.yaw && s.tip_above <= t.aligned_height)
      m["aligned"] = r.now();
  });
}

TaskCheck PlugTask::check(SimRobot& robot) const {
  TaskCheck c;
  c.has_criterion = true;
  const auto& marks = robot.task_marks();
  const auto socket_mark = marks.find("socket");
  if (socket_mark == marks.end()) {
    c.details = {{"reason", "no start socket: the task's reset() did not run"}};
    return c;
  }
  const int socket = static_cast<int>(socket_mark->second);
  const PlugState s = state(robot, socket);
  const auto& t = thresholds_;
  json touched = json::array();
  for (const auto& other : robot.contacts_of(kPlug))
    if (is_robot_body(other)) touched.push_back(other);
  const bool pulled_out = marks.contains("pulled_out");
  const bool seated = std::abs(s.depth_above) <= t.seated_depth;
  const bool in_socket = s.lateral <= t.socket_lateral && s.yaw_error <= t.yaw && s.tilt <= t.tilt;
  const bool released = touched.empty();
  c.success = pulled_out && seated && in_socket && released;
  // Stages reached; 1 only for the whole check.
  double progress = 0.0;
  if (marks.contains("grasped")) progress = 0.25;
  if (pulled_out) progress = 0.5;
  if (marks.contains("aligned")) progress = 0.75;
  c.progress = c.success ? 1.0 : progress;
  const auto strip = robot.body(kStrip).pose.position;
  const double strip_moved =
      std::hypot(strip.x() - marks.at("strip_start_x"), strip.y() - marks.at("strip_start_y"));
  c.details = {{"socket", socket},
               {"nearest_socket", s.nearest_socket},
               {"depth_above_m", s.depth_above},
               {"prong_tips_above_m", s.tip_above},
               {"lateral_error_m", s.lateral},
               {"yaw_error_rad", s.yaw_error},
               {"tilt_rad", s.tilt},
               {"grasped", marks.contains("grasped")},
               {"pulled_out", pulled_out},
               {"aligned", marks.contains("aligned")},
               {"seated", seated},
               {"in_socket", in_socket},
               {"released", released},
               {"touched_by", touched},
               {"strip_moved_m", strip_moved}};
  return c;
}

std::unique_ptr<Oracle> PlugTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<PlugOracle>(*this, robot);
}

std::unique_ptr<Task> make_plug_task(const json& spec, TaskInfo info) {
  return std::make_unique<PlugTask>(spec, std::move(info));
}

// ---------------------------------------------------------------------------------------------

PlugOracle::PlugOracle(const PlugTask& task, SimRobot& robot) : task_(task), robot_(robot) {
  const auto& marks = robot_.task_marks();
  const auto it = marks.find("socket");
  socket_ = it != marks.end() ? static_cast<int>(it->second) : task_.state(robot_).nearest_socket;
  const auto plug = robot_.body(PlugTask::kPlug).pose.position;
  arm_ = plug.y() >= 0.0 || robot_.profile().arms.size() < 2 ? 0 : 1;  // the arm on its side
}

Eigen::Vector3d PlugOracle::to_base(const Eigen::Vector3d& world) const {
  return robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world.inverse().transform(world);
}

// Tool yaw (base frame) that closes the jaws along the plug's x axis (tool y is the jaw axis).
double PlugOracle::plug_yaw() const {
  const auto& base = robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world;
  const Eigen::Vector3d x =
      base.orientation.inverse() *
      (robot_.body(PlugTask::kPlug).pose.orientation * Eigen::Vector3d::UnitX());
  return half_turn_wrap(std::atan2(x.y(), x.x()) - M_PI / 2);
}

std::string PlugOracle::move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) {
  target_ = poses.back().head<3>();
  yaw_ = poses.back().w();
  return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
}

std::string PlugOracle::gripper(double opening, const std::string& note) const {
  return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
}

std::string PlugOracle::finish(bool success) const {
  if (success)
    return done_call("the plug was pulled out and is fully seated again in socket " +
                         std::to_string(socket_ + 1) + ", released",
                     "aligned the prongs over the holes before pushing down");
  return give_up_call(
      "the plug did not seat after " + std::to_string(attempts_) + " insertion attempts",
      "the prongs jammed on the socket's face");
}

std::string PlugOracle::next_reply() {
  const auto m = robot_.measure()[static_cast<size_t>(arm_)];
  const Eigen::Vector3d tcp = m.tcp.position;
  const geometry::Pose plug = robot_.body(PlugTask::kPlug).pose;
  const Eigen::Vector3d p = to_base(plug.position);
  const double housing = 2 * task_.geometry().housing_half.z();
  const std::string socket = "socket " + std::to_string(socket_ + 1);
  const geometry::Pose strip = task_.strip_pose(robot_);
  const double top = strip.transform({0, 0, task_.geometry().strip_height}).z();
  // The last commanded target when the arm got there (it absorbs the arm's steady error), else the
  // measured pose (the move was refused).
  const bool arrived = (tcp - target_).norm() < 0.004;
  const Eigen::Vector3d from = arrived ? target_ : tcp;
  if (!arrived) {
    const Eigen::Vector3d jaw = m.tcp.orientation * Eigen::Vector3d::UnitY();
    yaw_ = std::atan2(-jaw.x(), jaw.y());
  }
  switch (phase_) {
    case Phase::approach: {
      // The square housing can be taken across either pair of faces, and the jaws are symmetric:
      // four tool yaws, the one nearest the arm's zero first, the next after an unreachable one.
      std::array<double, 4> yaws{};
      for (int k = 0; k < 4; ++k) yaws[static_cast<size_t>(k)] = wrap_pi(plug_yaw() + k * M_PI / 2);
      std::sort(yaws.begin(), yaws.end(),
                [](double a, double b) { return std::abs(a) < std::abs(b); });
      // From home the first try goes by the park pose; a refused one goes straight there.
      const double yaw = yaws[static_cast<size_t>(std::max(0, yaw_choice_ - 1) % 4)];
      const double cruise = p.z() + housing + kCruiseAbove;
      std::vector<Eigen::Vector4d> path;
      if (tcp.z() > 0.25 && yaw_choice_ == 0)
        path.push_back({kPark.x(), kPark.y(), kPark.z(), 0.0});  // from home
      else if (tcp.z() < cruise - 0.01)
        path.push_back({tcp.x(), tcp.y(), cruise, yaw_});
      path.push_back({p.x(), p.y(), cruise, yaw});
      phase_ = Phase::open;
      return move(path, "above the plug, jaws across its housing");
    }
    case Phase::open:
      if ((tcp.head<2>() - p.head<2>()).norm() > 0.01) {  // the approach was refused
        if (++grasp_tries_ > kGraspTries) return finish(false);
        ++yaw_choice_;
        phase_ = Phase::approach;
        return next_reply();
      }
      phase_ = Phase::descend;
      return gripper(kPregrasp, "open before descending onto the plug");
    case Phase::descend:
      phase_ = Phase::close;
      return move({{p.x(), p.y(), p.z() + housing - kGraspBelowTop, yaw_}},
                  "descend around the plug's housing");
    case Phase::close:
      phase_ = Phase::pull;
      return gripper(0.0, "grasp the plug");
    case Phase::pull: {
      if (m.gripper_normalized < 0.15 || !m.gripper_contact) {  // closed on nothing
        if (++grasp_tries_ > kGraspTries) return finish(false);
        phase_ = Phase::approach;
        return gripper(kPregrasp, "missed the plug; open and retry");
      }
      // Straight up until the prong tips are well clear of the holes.
      const double lift = top + task_.geometry().prong_length + kPullClear - plug.position.z();
      phase_ = Phase::align;
      align_tries_ = 0;
      return move({{from.x(), from.y(), from.z() + std::max(lift, 0.0), yaw_}},
                  "pull the plug straight out of " + socket);
    }
    case Phase::align: {
      // Where the held plug is against the socket it came from, corrected on the measured pose.
      const Eigen::Vector3d s_world = strip.transform(task_.geometry().socket_in_strip(socket_));
      const Eigen::Vector3d s = to_base(s_world);
      const auto heading = [](const Eigen::Quaterniond& q) {
        const Eigen::Vector3d x = q * Eigen::Vector3d::UnitX();
        return std::atan2(x.y(), x.x());
      };
      const double e = half_turn_wrap(heading(strip.orientation) - heading(plug.orientation));
      // Aligned first at 5 mm, then again at 1.5 mm above the face, so that the arm's drift
      // during the push (a few millimetres over 26 mm) cannot carry the tips onto the face.
      const double hover = top + task_.geometry().prong_length + (entry_ ? kEntry : kHover);
      const double lateral = (s.head<2>() - p.head<2>()).norm();
      const bool level = std::abs(plug.position.z() - hover) < (entry_ ? 0.001 : 0.002);
      if ((lateral <= kAlignLateral && std::abs(e) <= kAlignYaw && level) ||
          align_tries_ >= kAlignTries) {
        align_tries_ = 0;
        if (!entry_) {
          entry_ = true;
          return next_reply();
        }
        entry_ = false;
        phase_ = Phase::insert;
        return next_reply();
      }
      ++align_tries_;
      // The TCP that puts the plug over the socket if the grasp holds: turn by e about the plug.
      const Eigen::Vector2d arm = tcp.head<2>() - p.head<2>();
      const Eigen::Vector2d want = s.head<2>() + Eigen::Rotation2Dd(e) * arm;
      const Eigen::Vector2d step = want - tcp.head<2>();
      return move({{from.x() + step.x(), from.y() + step.y(),
                    from.z() + (hover - plug.position.z()), wrap_pi(yaw_ + e)}},
                  "align the plug over " + socket);
    }
    case Phase::insert: {
      phase_ = Phase::release;
      const double down = plug.position.z() - (top - kPress);
      return move({{from.x(), from.y(), from.z() - down, yaw_}}, "push the plug into " + socket);
    }
    case Phase::release:
      phase_ = Phase::retreat;
      return gripper(kPregrasp, "the plug is in; release it");
    case Phase::retreat:
      phase_ = Phase::verify;
      return move({{tcp.x(), tcp.y(), tcp.z() + kCruiseAbove, yaw_},
                   {kPark.x(), kPark.y(), kPark.z(), 0.0}},
                  "withdraw from the plug and park");
    case Phase::verify: {
      ++attempts_;
      if (task_.check(robot_).success) return finish(true);
      if (attempts_ >= kAttempts) return finish(false);
      phase_ = Phase::approach;
      grasp_tries_ = 0;
      return next_reply();
    }
  }
  return finish(false);
}

}  // namespace gptpolicy::sim::tasks
