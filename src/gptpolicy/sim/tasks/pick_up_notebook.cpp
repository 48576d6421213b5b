#include "gptpolicy/sim/tasks/pick_up_notebook.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using nlohmann::json;

constexpr const char* kBody = "notebook";

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(9);
  ss << v;
  return ss.str();
}

// One pose of a move: TCP position and orientation in the world.
struct WorldPose {
  Vector3d position;
  Quaterniond orientation;
};

// A tool whose jaws close vertically: tool z along the horizontal direction u, tool y up or down.
Quaterniond level_tool(const Vector3d& u, bool jaw_axis_up) {
  const Vector3d z = Vector3d(u.x(), u.y(), 0.0).normalized();
  const Vector3d y = jaw_axis_up ? Vector3d::UnitZ() : Vector3d(-Vector3d::UnitZ());
  Eigen::Matrix3d r;
  r.col(0) = y.cross(z);
  r.col(1) = y;
  r.col(2) = z;
  return Quaterniond(r).normalized();
}

// Tool down turned by yaw, in the world (the profiles' bases are not rotated about z by design,
// but the call converts through the base pose anyway).
Quaterniond tool_down(double yaw) {
  const auto q = tool_down_quat(yaw);
  return Quaterniond(q[3], q[0], q[1], q[2]);
}

class PickUpNotebookOracle : public Oracle {
 public:
  PickUpNotebookOracle(const PickUpNotebookTask& task, SimRobot& robot, const json& params)
      : task_(task), robot_(robot) {
    const auto get = [&](const char* key, double fallback) {
      return oracle_param(params, key, fallback);
    };
    overhang_ = get("overhang_m", 0.065);
    edge_clearance_ = get("grip_edge_clearance_m", 0.04);
    bite_ = get("bite_m", 0.035);
    tilt_ = get("tilt_rad", 1.45);
    lift_ = get("lift_m", 0.16);
    max_pushes_ = static_cast<int>(get("max_pushes", 3));
    jaw_up_ = get("jaw_axis_up", 1.0) > 0.5;
    pitch_ = get("tool_pitch_rad", 0.0);
    raise_ = get("grip_raise_m", 0.0);
    approach_yaw_ = get("approach_yaw_rad", 0.0);
    tilt_pitch_ = get("tilt_pitch_rad", 0.0);
    tilt_spin_ = get("tilt_spin_rad", 0.0);
    const Vector3d c = robot_.body(kBody).pose.position;
    arm_ = (c.y() >= 0.0 || robot_.profile().arms.size() < 2) ? 0 : 1;
    side_ = arm_ == 0 ? 1.0 : -1.0;
    pad_reach_ = pad_reach_below_tcp(robot_, robot_.arm_names()[static_cast<size_t>(arm_)]);
  }

  std::string next_reply() override {
    const TableTop table = PickUpNotebookTask::table_top(robot_);
    const double edge = side_ > 0 ? table.y_high : -table.y_low;  // |y| of the side edge
    const auto tcp = robot_.measure()[static_cast<size_t>(arm_)].tcp;
    const Vector3d tcp_world =
        robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world.transform(tcp.position);
    // A move that was refused or stopped short leaves the TCP away from its target.
    if (expect_ && phase_ != Phase::finished && (tcp_world - *expect_).norm() > 0.01)
      return finish("a move did not reach its target (" +
                    std::to_string((tcp_world - *expect_).norm()) + " m away)");
    expect_.reset();
    switch (phase_) {
      case Phase::close:
        phase_ = Phase::above_push;
        return gripper(0.0, "close the gripper to push the notebook with its fingertips");
      case Phase::above_push: {
        plan_push(edge);
        phase_ = Phase::lower_push;
        return move({{{push_from_.x(), push_from_.y(), 0.07}, tool_down(push_yaw_)}},
                    "move above the notebook's inner side");
      }
      case Phase::lower_push:
        phase_ = Phase::push;
        return move({{push_from_, tool_down(push_yaw_)}},
                    "lower the closed fingers onto the table beside the notebook");
      case Phase::push:
        ++pushes_;
        phase_ = Phase::after_push;
        return move({{push_to_, tool_down(push_yaw_)}},
                    "push the notebook out over the table's side edge");
      case Phase::after_push: {
        phase_ = Phase::open;
        return move({{{tcp_world.x(), tcp_world.y(), 0.07}, tool_down(push_yaw_)}},
                    "lift the fingers off the table");
      }
      case Phase::open: {
        if (!plan_grip(edge)) {
          if (pushes_ >= max_pushes_) return finish("the notebook does not overhang the edge");
          phase_ = Phase::lower_push;
          plan_push(edge);
          return move({{{push_from_.x(), push_from_.y(), 0.07}, tool_down(push_yaw_)}},
                      "the overhang is too small; push the notebook further out");
        }
        phase_ = Phase::above_grip;
        return gripper(1.0, "open the gripper for the overhang");
      }
      case Phase::above_grip: {
        phase_ = Phase::lower_grip;
        const Vector3d p = grip_ - (bite_ + 0.03) * approach_;
        return move({{{p.x(), p.y(), 0.08}, grip_tool_}},
                    "turn the tool level beside the table edge, jaws above and below the "
                    "notebook's overhang");
      }
      case Phase::lower_grip: {
        phase_ = Phase::enter;
        return move({{grip_ - (bite_ + 0.03) * approach_, grip_tool_}},
                    "lower the open jaws to the notebook's height beside the table edge");
      }
      case Phase::enter:
        phase_ = Phase::grasp;
        return move({{grip_, grip_tool_}}, "slide the jaws over and under the overhang");
      case Phase::grasp:
        phase_ = Phase::tilt;
        return gripper(0.0, "pinch the overhang between the jaws");
      case Phase::tilt: {
        if (robot_.measure()[static_cast<size_t>(arm_)].gripper_normalized < 0.05)
          return finish("the jaws closed on nothing");
        // Turn the notebook up about its inner bottom edge, which stays on the table.
        std::vector<WorldPose> path;
        const int n = 8;
        for (int i = 1; i <= n; ++i) {
          const Eigen::AngleAxisd r((tilt_ - lifted_) * i / n, tilt_axis());
          const Quaterniond tool =
              Quaterniond(Eigen::AngleAxisd(tilt_pitch_ * i / n, pitch_axis())) * grip_tool_;
          // Turned with the notebook alone, the wrist's pitch joint passed its limit at the top
          // (5 of 20 seeds); the jaws also turn about the notebook's normal (the pads twist on
          // its faces, the pinch holds), which keeps it inside.
          const Vector3d normal = Eigen::AngleAxisd(lifted_, tilt_axis()) * Vector3d::UnitZ();
          const Quaterniond spin(Eigen::AngleAxisd(side_ * tilt_spin_ * i / n, normal));
          path.push_back({pivot_ + r * (grip_ - pivot_), Quaterniond(r) * spin * tool});
        }
        tilted_ = path.back();
        aligned_ = Quaterniond(Eigen::AngleAxisd(tilt_ - lifted_, tilt_axis())) * square_tool_;
        phase_ = Phase::let_go;
        return move(path, "stand the notebook up on its inner edge, turning about it");
      }
      case Phase::let_go:
        phase_ = Phase::realign;
        return gripper(1.0, "let go: the notebook stands on its inner edge");
      case Phase::realign: {
        // The jaws were tipped to clear the table; square them to the standing notebook's faces
        // (from its pose now): jaw axis along the face normal, tool along the short side.
        const auto pose = robot_.body(kBody).pose;
        const Quaterniond now = tilted_.orientation;
        Vector3d y = pose.orientation * Vector3d::UnitZ();
        if (y.dot(now * Vector3d::UnitY()) < 0.0) y = -y;
        Vector3d z = pose.orientation * Vector3d::UnitY();
        if (z.dot(now * Vector3d::UnitZ()) < 0.0) z = -z;
        z = (z - z.dot(y) * y).normalized();
        Eigen::Matrix3d r;
        r.col(0) = y.cross(z);
        r.col(1) = y;
        r.col(2) = z;
        aligned_ = Quaterniond(r).normalized();
        phase_ = Phase::pinch_top;
        return move({{tilted_.position, aligned_}},
                    "turn the open jaws square to the notebook's faces at its top");
      }
      case Phase::pinch_top:
        phase_ = Phase::lift;
        return gripper(0.0, "pinch the standing notebook near its top edge");
      case Phase::lift: {
        if (robot_.measure()[static_cast<size_t>(arm_)].gripper_normalized < 0.05)
          return finish("the jaws closed on nothing at the top edge");
        phase_ = Phase::finished;
        return move({{tilted_.position + Vector3d(0, 0, lift_), aligned_}},
                    "lift the notebook clear of the table");
      }
      case Phase::finished:
        break;
    }
    return finish("");
  }

 private:
  enum class Phase {
    close,
    above_push,
    lower_push,
    push,
    after_push,
    open,
    above_grip,
    lower_grip,
    enter,
    grasp,
    tilt,
    let_go,
    realign,
    pinch_top,
    lift,
    finished
  };
  const PickUpNotebookTask& task_;
  SimRobot& robot_;
  int arm_ = 0, pushes_ = 0, max_pushes_ = 3;
  double side_ = 1.0, pad_reach_ = 0.02;
  double overhang_ = 0.065, edge_clearance_ = 0.04, bite_ = 0.035, tilt_ = 1.45, lift_ = 0.16;
  bool jaw_up_ = true;  //!< the right arm's jaw axis up at the pinch; the left arm's is mirrored
  double pitch_ = 0.0;  //!< the level tool tipped down by this, lifting the wrist and forearm
  double raise_ = 0.0;  //!< TCP above the notebook's middle at the pinch
  double tilt_pitch_ = 0.0;     //!< the jaws tipped further by this over the turn (rad)
  double tilt_spin_ = 0.0;      //!< the jaws turned about the notebook's normal over the turn (rad)
  double approach_yaw_ = 0.25;  //!< the jaws' heading turned from the short side towards the table
  double lifted_ = 0.0;         //!< the notebook's tilt once pinched (rad)
  Phase phase_ = Phase::close;
  Vector3d push_from_, push_to_;
  double push_yaw_ = 0.0;
  Vector3d grip_, approach_, outward_, pivot_;
  Quaterniond grip_tool_;
  WorldPose tilted_;
  Quaterniond square_tool_, aligned_;  //!< the jaws square to the notebook: flat, stood up
  std::optional<Vector3d> expect_;     //!< where the last move should have brought the TCP

  // Tipping the jaws down about this axis lifts the wrist.
  Vector3d pitch_axis() const { return Vector3d::UnitZ().cross(approach_).normalized(); }

  // Turning about this axis raises the notebook's outer end (its inner bottom edge stays put).
  Vector3d tilt_axis() const { return outward_.cross(Vector3d::UnitZ()).normalized(); }

  // The notebook's long axis pointing outward (towards the side edge).
  Vector3d outward_axis() const {
    const auto pose = robot_.body(kBody).pose;
    Vector3d a = pose.orientation * Vector3d::UnitX();
    a.z() = 0.0;
    a.normalize();
    return side_ * a.y() >= 0.0 ? a : Vector3d(-a);
  }

  // Pusher path: from 2 cm inside the notebook's inner face (at its centre's x) outward until
  // its outer extent lies overhang_ beyond the side edge.
  void plan_push(double edge) {
    const auto pose = robot_.body(kBody).pose;
    const auto& s = task_.spec();
    const Vector3d a = outward_axis();
    const Vector3d c = pose.position;
    double outer = 0.0;
    for (const auto& p : task_.corners(robot_)) outer = std::max(outer, side_ * p.y());
    // The inner face's line, cut at the centre's x.
    const Vector3d f = c - a * (s.length / 2);
    const Vector3d b(-a.y(), a.x(), 0.0);
    const double t = std::abs(b.x()) > 1e-6 ? (c.x() - f.x()) / b.x() : 0.0;
    const double face_y = f.y() + t * b.y();
    const double pad_half = 0.008;  // closed pads: half their thickness along the closing axis
    const double travel = std::max(0.0, edge + overhang_ - outer);
    const double z = pad_reach_ + 0.003;
    push_from_ = {c.x(), face_y - side_ * (pad_half + 0.02), z};
    push_to_ = {c.x(), face_y + side_ * (travel - pad_half), z};
    // Closing axis along a, so a pad's face pushes; the jaws look the same after a half turn.
    push_yaw_ = std::atan2(a.y(), a.x()) - M_PI / 2;
    push_yaw_ -= M_PI * std::round(push_yaw_ / M_PI);
  }

  // The grip on the overhang: TCP beyond the edge by edge_clearance_, bite_ inside the notebook's
  // end nearest the robot, tool level along the notebook's short axis. False when the overhang
  // is too small for it.
  bool plan_grip(double edge) {
    const auto pose = robot_.body(kBody).pose;
    const auto& s = task_.spec();
    const Vector3d a = outward_axis();
    Vector3d u(-a.y(), a.x(), 0.0);  // along the short side, pointing away from the robot
    if (u.x() < 0.0) u = -u;
    const Vector3d c = pose.position;
    const double lateral = side_ * (edge + edge_clearance_);
    const double tb = -s.width / 2 + bite_ - 0.02;  // pad centre along u from the centre
    if (std::abs(a.y()) < 0.3) return false;
    const double ta = (lateral - c.y() - tb * u.y()) / a.y();
    if (ta > s.length / 2 - 0.006 || ta < 0.0) return false;
    outward_ = a;
    // The jaws enter straight away from the robot (whatever the notebook's heading), so the
    // wrist keeps its distance from the table's side; approach_yaw_ turns them towards it.
    approach_ = Eigen::AngleAxisd(-side_ * approach_yaw_, Vector3d::UnitZ()) * Vector3d::UnitX();
    grip_ = c + ta * a + tb * u;
    pivot_ = c - a * (s.length / 2);
    pivot_.z() = c.z() - s.thickness / 2;
    // Closing with the TCP above the notebook's middle, the lower jaw lifts the overhang and the
    // notebook turns up about its inner edge by `lifted_`: the jaws turn with it, to meet it flat.
    grip_.z() = c.z() + raise_;
    const Vector3d arm = grip_ - pivot_;
    lifted_ = std::atan2(raise_, std::hypot(arm.x(), arm.y()));
    square_tool_ = Quaterniond(Eigen::AngleAxisd(lifted_, tilt_axis())) *
                   level_tool(approach_, jaw_up_ == (side_ < 0));
    grip_tool_ =
        Quaterniond(Eigen::AngleAxisd(lifted_, tilt_axis())) *
        Quaterniond(Eigen::AngleAxisd(pitch_, Vector3d::UnitZ().cross(approach_).normalized())) *
        level_tool(approach_, jaw_up_ == (side_ < 0));
    return true;
  }

  geometry::Pose in_base(const WorldPose& w) const {
    const auto& base = robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world;
    geometry::Pose p;
    p.position = w.position;
    p.orientation = w.orientation;
    return base.inverse() * p;
  }

  std::string move(const std::vector<WorldPose>& poses, const std::string& note) {
    expect_ = poses.back().position;
    const auto& names = robot_.arm_names();
    json seq = json::array();
    for (const auto& w : poses) {
      const auto p = in_base(w);
      const auto& q = p.orientation;
      json entry = json::object();
      for (std::size_t i = 0; i < names.size(); ++i)
        entry[names[i]] = static_cast<int>(i) == arm_
                              ? json{{"pose_xyzquat",
                                      {p.position.x(), p.position.y(), p.position.z(), q.x(), q.y(),
                                       q.z(), q.w()}}}
                              : json(nullptr);
      seq.push_back(entry);
    }
    if (seq.size() == 1)
      return json{{"name", "move_to"}, {"arguments", {{"target", seq[0]}, {"note", note}}}}.dump();
    return json{{"name", "move_eef_chunk"}, {"arguments", {{"poses", seq}, {"note", note}}}}.dump();
  }

  std::string gripper(double opening, const std::string& note) const {
    return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
  }

  std::string finish(const std::string& problem) {
    phase_ = Phase::finished;
    if (!problem.empty())
      return give_up_call(problem, "the notebook has to overhang the edge before a pinch holds it");
    return done_call("the notebook is lifted clear of the table",
                     "slid over the side edge, pinched by the overhang with the jaws closing "
                     "vertically, stood up on its inner edge and lifted");
  }
};

}  // namespace

PickUpNotebookTask::PickUpNotebookTask(const json& spec, TaskInfo info)
    : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    auto& s = spec_;
    const json &nb = r.object(spec, "", "notebook"), &place = r.object(spec, "", "placement"),
               &rule = r.object(spec, "", "success");
    const Eigen::VectorXd size = r.numbers(nb, "notebook.", "size_m", 3);
    r.field = "notebook.size_m";
    if ((size.array() <= 0.0).any()) throw std::runtime_error("sizes must be positive");
    s.length = size[0];
    s.width = size[1];
    s.thickness = size[2];
    s.mass = r.positive_or(nb, "notebook.", "mass_kg", s.mass);
    s.friction = r.positive_or(nb, "notebook.", "friction", s.friction);
    if (nb.contains("rgba")) {
      const Eigen::VectorXd c = r.numbers(nb, "notebook.", "rgba", 4);
      for (int i = 0; i < 4; ++i) s.rgba[static_cast<size_t>(i)] = c[i];
    }
    s.x_range = r.range(place, "placement.", "x_m");
    s.y_abs_range = r.range(place, "placement.", "y_abs_m");
    s.yaw_offset_range = r.range(place, "placement.", "yaw_offset_rad");
    r.field = "placement.y_abs_m";
    if (s.y_abs_range[0] < 0.0) throw std::runtime_error("must not be negative");
    s.corner_clearance_m =
        r.positive_or(rule, "success.", "corner_clearance_m", s.corner_clearance_m);
    s.overhang_full_credit_m =
        r.positive_or(rule, "success.", "overhang_full_credit_m", s.overhang_full_credit_m);
    r.field = "oracle";
    oracle_ = spec.contains("oracle") ? spec["oracle"] : json::object();
    if (!oracle_.is_object()) throw std::runtime_error("is not an object");
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string PickUpNotebookTask::objects_xml() const {
  const auto& s = spec_;
  const std::string half = num(s.length / 2) + " " + num(s.width / 2) + " " + num(s.thickness / 2);
  std::string rgba;
  for (double c : s.rgba) rgba += (rgba.empty() ? "" : " ") + num(c);
  std::string x;
  x += "<body name=\"notebook\" pos=\"0.3 0 " + num(s.thickness / 2) +
       "\"><freejoint name=\"notebook\"/>";
  x += "<geom name=\"notebook\" type=\"box\" size=\"" + half + "\" mass=\"" + num(s.mass) +
       "\" rgba=\"" + rgba + "\" friction=\"" + num(s.friction) + " 0.01 0.001\" condim=\"4\"/>";
  // A label on the cover and the page block's edge, visual only: shows the notebook's heading.
  x += "<geom name=\"notebook_label\" type=\"box\" size=\"" + num(s.length * 0.18) + " " +
       num(s.width * 0.25) + " 0.0003\" pos=\"" + num(s.length * 0.15) + " 0 " +
       num(s.thickness / 2) +
       "\" rgba=\"0.95 0.95 0.9 1\" contype=\"0\" conaffinity=\"0\" "
       "mass=\"0.0001\"/>";
  x += "<geom name=\"notebook_spine\" type=\"box\" size=\"0.006 " + num(s.width / 2) + " " +
       num(s.thickness / 2 + 0.0003) + "\" pos=\"" + num(-s.length / 2 + 0.005) +
       " 0 0\" rgba=\"0.08 0.15 0.35 1\" contype=\"0\" conaffinity=\"0\" mass=\"0.0001\"/>";
  x += "</body>\n";
  return x;
}

TableTop PickUpNotebookTask::table_top(const SimRobot& robot) {
  TableTop t;
  const mjModel* m = robot.model();
  const int g = mj_name2id(m, mjOBJ_GEOM, "table");
  if (g < 0) return t;
  const mjData* d = const_cast<SimRobot&>(robot).data();
  const double* p = d->geom_xpos + 3 * g;
  const double* h = m->geom_size + 3 * g;
  t = {p[0] - h[0], p[0] + h[0], p[1] - h[1], p[1] + h[1], p[2] + h[2]};
  return t;
}

std::array<Vector3d, 8> PickUpNotebookTask::corners(const SimRobot& robot) const {
  const auto pose = robot.body(kBody).pose;
  const Vector3d half(spec_.length / 2, spec_.width / 2, spec_.thickness / 2);
  std::array<Vector3d, 8> out;
  for (int c = 0; c < 8; ++c)
    out[static_cast<size_t>(c)] = pose.transform(Vector3d(
        c & 1 ? half.x() : -half.x(), c & 2 ? half.y() : -half.y(), c & 4 ? half.z() : -half.z()));
  return out;
}

double PickUpNotebookTask::overhang(const SimRobot& robot) const {
  const TableTop t = table_top(robot);
  double beyond = 0.0;
  for (const auto& p : corners(robot))
    beyond =
        std::max({beyond, t.x_low - p.x(), p.x() - t.x_high, t.y_low - p.y(), p.y() - t.y_high});
  return beyond;
}

void PickUpNotebookTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  const auto& s = spec_;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(s.x_range[0], s.x_range[1]),
      uy(s.y_abs_range[0], s.y_abs_range[1]), uyaw(s.yaw_offset_range[0], s.yaw_offset_range[1]);
  const double side = (rng() & 1u) ? 1.0 : -1.0;
  geometry::Pose p;
  p.position = {ux(rng), side * uy(rng), s.thickness / 2 + 1e-4};
  p.orientation = Quaterniond(Eigen::AngleAxisd(M_PI / 2 + uyaw(rng), Vector3d::UnitZ()));
  robot.set_body_pose(kBody, p);
  robot.hold(0.3);  // settles flat on the table
}

TaskCheck PickUpNotebookTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  const TableTop t = table_top(robot);
  TaskCheck c;
  c.has_criterion = true;
  int clear = 0;
  double lowest = 1e9;
  for (const auto& p : corners(robot)) {
    const double h = p.z() - t.z;
    lowest = std::min(lowest, h);
    clear += h >= s.corner_clearance_m;
  }
  const double beyond = overhang(robot);
  c.success = clear == 8;
  const double progress =
      0.3 * std::min(1.0, beyond / s.overhang_full_credit_m) + 0.7 * clear / 8.0;
  c.progress = c.success ? 1.0 : std::min(progress, 1.0 - 1e-9);
  const auto pose = robot.body(kBody).pose;
  c.details = {{"corners_clear", clear},
               {"lowest_corner_above_table_m", lowest},
               {"overhang_m", beyond},
               {"notebook_xyz", {pose.position.x(), pose.position.y(), pose.position.z()}},
               {"notebook_tilt_rad",
                std::acos(std::clamp((pose.orientation * Vector3d::UnitZ()).z(), -1.0, 1.0))}};
  return c;
}

std::unique_ptr<Oracle> PickUpNotebookTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<PickUpNotebookOracle>(*this, robot, oracle_);
}

HumanScript PickUpNotebookTask::human_script(SimRobot& robot, std::uint32_t /*seed*/) const {
  // The path follows the scene after reset(robot, seed): privileged notebook pose.
  const auto& s = spec_;
  const TableTop t = table_top(robot);
  const auto pose = robot.body(kBody).pose;
  const Vector3d c = pose.position;
  const double side = c.y() >= 0.0 ? 1.0 : -1.0;
  const double edge = side > 0 ? t.y_high : -t.y_low;
  Vector3d a = pose.orientation * Vector3d::UnitX();
  a.z() = 0.0;
  a.normalize();
  if (side * a.y() < 0.0) a = -a;
  double inner = 1e9, outer = -1e9;  // the notebook's extent along the side, |y|
  for (const auto& p : corners(robot)) {
    inner = std::min(inner, side * p.y());
    outer = std::max(outer, side * p.y());
  }
  const double overhang = 0.07;  // the hand slides it out this far beyond the edge
  const double travel = std::max(0.0, edge + overhang - outer);
  const double yaw_out = std::atan2(side, 0.0);  // fingers pointing towards the side edge
  // The fingertips' front pushes (human_hand_xml: capsules ending 2.9 cm ahead of the grasp
  // point, 7.5 mm thick); tipped up by push_pitch they stand vertical, 8.8 mm above the grasp
  // point at their lower ends, so they cover the notebook's edge and do not wedge under it.
  const double push_pitch = -0.17, finger_front = 0.037;
  const double z_push = t.z + 0.001 - 0.0088;
  const Vector3d behind(c.x(), side * (inner - finger_front - 0.015), z_push);
  const Vector3d pushed(c.x(), side * (inner - finger_front + travel), z_push);
  // After the slide the overhang's middle, taken from outside the table with the fingers on the
  // cover: at pitch 0.3 the fingertips reach 1.23 cm below the grasp point, which stays 1.3 cm
  // above the cover (within grasp_reach_m of its surface).
  const double grip_pitch = 0.3;
  const Vector3d grip(c.x(), side * (edge + overhang / 2), t.z + s.thickness + 0.0133);
  HumanScript h;
  auto add = [&](Vector3d p, double yaw, double pitch, double dur, std::string grasp, bool release,
                 std::string note) {
    HandKeyframe k;
    k.position = p;
    k.yaw = yaw;
    k.pitch = pitch;
    k.duration_s = dur;
    k.grasp = std::move(grasp);
    k.release = release;
    k.note = std::move(note);
    h.keyframes.push_back(std::move(k));
  };
  add(behind + Vector3d(0, 0, 0.12), yaw_out, push_pitch, 2.0, "", false,
      "the hand comes over the notebook's inner side");
  add(behind, yaw_out, push_pitch, 1.5, "", false,
      "the hand lowers onto the table beside the notebook");
  add(pushed, yaw_out, push_pitch, 4.0, "", false,
      "the hand slides the notebook out over the table's edge");
  // Up first, so that the hand turning round does not sweep the notebook back.
  add(pushed + Vector3d(0, 0, 0.08), yaw_out, push_pitch, 1.0, "", false,
      "the hand lifts off the notebook");
  add(grip + Vector3d(0, side * 0.06, 0.05), yaw_out + M_PI, grip_pitch, 2.0, "", false,
      "the hand moves round to the overhanging part, outside the table");
  add(grip, yaw_out + M_PI, grip_pitch, 1.5, kBody, false,
      "the hand takes the notebook by its overhang, fingers on the cover");
  add(grip + Vector3d(0, side * 0.03, 0.15), yaw_out + M_PI, grip_pitch, 2.5, "", false,
      "the hand lifts the notebook clear of the table");
  h.hold_end_s = 1.5;
  return h;
}

std::unique_ptr<Task> make_pick_up_notebook(const json& spec, TaskInfo info) {
  return std::make_unique<PickUpNotebookTask>(spec, std::move(info));
}

}  // namespace gptpolicy::sim::tasks
