#include "gptpolicy/sim/tasks/pick_red_towel.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

#include "gptpolicy/sim/oracle_calls.hpp"
#include "gptpolicy/sim/task_spec_reader.hpp"
#include "gptpolicy/sim/task_support.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

int id_of(const mjModel* m, mjtObj type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("towel: the scene has no " + name);
  return id;
}

// The finger-closing axis in the TCP site's frame (finger_a's slide axis), from the model.
Eigen::Vector3d closing_axis_in_tcp(SimRobot& robot, const std::string& arm) {
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  const int j = id_of(m, mjOBJ_JOINT, arm + "_finger_a");
  const int site = id_of(m, mjOBJ_SITE, arm + "_tcp");
  const Eigen::Vector3d axis(d->xaxis + 3 * j);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> r(d->site_xmat + 9 * site);
  return r.transpose() * axis;
}

// Half the thickness of a pad along its finger's closing axis.
double pad_half_thickness(SimRobot& robot, const std::string& arm) {
  const mjModel* m = robot.model();
  const int j = id_of(m, mjOBJ_JOINT, arm + "_finger_a");
  const int g = id_of(m, mjOBJ_GEOM, arm + "_pad_a");
  const Eigen::Vector3d axis(m->jnt_axis + 3 * j);
  const Eigen::Vector3d size(m->geom_size + 3 * g);
  return size.cwiseProduct(axis.cwiseAbs()).sum();
}

double finger_travel(const SimRobot& robot, const std::string& arm) {
  const mjModel* m = robot.model();
  const int j = id_of(m, mjOBJ_JOINT, arm + "_finger_a");
  return m->jnt_range[2 * j + 1] - m->jnt_range[2 * j];
}

// move_to / move_eef_chunk for one arm like single_arm_move_call, each pose x, y, z (base
// frame), yaw of the tool-down orientation and a tilt of the tool's tip towards the base's +x
// (rad): tool-down the YAM wrist cannot reach above a TCP height of about 0.18 m.
std::string tilted_move_call(const std::vector<std::string>& arm_names, int arm,
                             const std::vector<std::array<double, 5>>& poses,
                             const std::string& note) {
  json seq = json::array();
  for (const auto& p : poses) {
    const auto d = tool_down_quat(p[3]);
    const Eigen::Quaterniond q = Eigen::AngleAxisd(-p[4], Eigen::Vector3d::UnitY()) *
                                 Eigen::Quaterniond(d[3], d[0], d[1], d[2]);
    json entry = json::object();
    for (std::size_t a = 0; a < arm_names.size(); ++a)
      entry[arm_names[a]] =
          static_cast<int>(a) == arm
              ? json{{"pose_xyzquat", {p[0], p[1], p[2], q.x(), q.y(), q.z(), q.w()}}}
              : json(nullptr);
    seq.push_back(entry);
  }
  if (seq.size() == 1)
    return json{{"name", "move_to"}, {"arguments", {{"target", seq[0]}, {"note", note}}}}.dump();
  return json{{"name", "move_eef_chunk"}, {"arguments", {{"poses", seq}, {"note", note}}}}.dump();
}

class PickTowelOracle : public Oracle {
 public:
  PickTowelOracle(const PickRedTowelTask& task, SimRobot& robot, const json& params)
      : task_(task), robot_(robot) {
    const auto get = [&](const char* key, double fallback) {
      return oracle_param(params, key, fallback);
    };
    clearance_ = get("pad_clearance_m", 0.002);
    cruise_z_ = get("cruise_z_m", 0.08);
    lift_z_ = get("lift_tcp_z_m", 0.3);
    lift_tilt_ = get("lift_tilt_rad", 0.5);
    max_attempts_ = static_cast<int>(get("max_attempts", 3));
    arm_ = PickRedTowelTask::right_arm(robot_);
    arm_name_ = robot_.arm_names()[static_cast<size_t>(arm_)];
    pad_reach_ = pad_reach_below_tcp(robot_, arm_name_);
    closing_tcp_ = closing_axis_in_tcp(robot_, arm_name_);
    pad_half_ = pad_half_thickness(robot_, arm_name_);
    travel_ = finger_travel(robot_, arm_name_);
  }

  std::string next_reply() override {
    const auto& s = task_.spec();
    const auto tcp = robot_.measure()[static_cast<size_t>(arm_)].tcp.position;
    switch (phase_) {
      case Phase::aim: {
        if (++attempts_ > max_attempts_) return finish("the towel kept slipping from the pinch");
        aim();
        phase_ = Phase::open;
        return move({{target_.x(), target_.y(), cruise_z_, yaw_}},
                    "move above the middle of the towel's edge nearest the right arm");
      }
      case Phase::open: {
        // The pads straddle the edge node: one outside the towel, one in the gap to the next row.
        const double gap = s.cloth.spacing_m - 2 * pad_half_;
        phase_ = Phase::descend;
        return gripper(std::clamp(gap / 2 / travel_, 0.05, 1.0),
                       "open the fingers to straddle the towel's edge");
      }
      case Phase::descend:
        phase_ = Phase::close;
        return move({{target_.x(), target_.y(), pad_reach_ + clearance_, yaw_}},
                    "lower the pads to just above the table around the edge");
      case Phase::close:
        phase_ = Phase::verify;
        return gripper(0.0, "pinch the towel's edge between the pads");
      case Phase::verify:
        if (robot_.measure()[static_cast<size_t>(arm_)].gripper_normalized <
                s.closed_min_normalized ||
            !task_.right_pads_on_towel(robot_)) {
          phase_ = Phase::back_off;
          return gripper(0.8, "missed the towel's edge; open again");
        }
        phase_ = Phase::lift;
        // Straight up tool-down first, then tilted so the wrist reaches high enough.
        return tilted_move_call(robot_.arm_names(), arm_,
                                {{tcp.x(), tcp.y(), cruise_z_ + 0.04, yaw_, 0.0},
                                 {tcp.x(), tcp.y(), lift_z_, yaw_, lift_tilt_}},
                                "lift the towel clear of the table, the tool tilted forward");
      case Phase::back_off:
        phase_ = Phase::aim;
        return move({{tcp.x(), tcp.y(), cruise_z_, yaw_}}, "lift the open gripper");
      case Phase::lift: {
        if (!task_.right_pads_on_towel(robot_)) {
          phase_ = Phase::back_off;
          return gripper(0.8, "the towel slipped out; open and try again");
        }
        const double low = cloth_lowest_z(robot_, s.cloth);
        if (low < s.lift_min_m + 0.01 && !raised_) {
          raised_ = true;
          return tilted_move_call(robot_.arm_names(), arm_,
                                  {{tcp.x(), tcp.y(), tcp.z() + 0.04, yaw_, lift_tilt_}},
                                  "lift a little higher: the towel still hangs low");
        }
        return finish("");
      }
      case Phase::finished:
        break;
    }
    return finish("");
  }

 private:
  enum class Phase { aim, open, descend, close, verify, back_off, lift, finished };
  const PickRedTowelTask& task_;
  SimRobot& robot_;
  int arm_ = 1;
  std::string arm_name_;
  double clearance_ = 0.002, cruise_z_ = 0.08, lift_z_ = 0.3, lift_tilt_ = 0.5;
  double pad_reach_ = 0.02, pad_half_ = 0.004, travel_ = 0.0375;
  Eigen::Vector3d closing_tcp_ = Eigen::Vector3d::UnitX();
  int max_attempts_ = 3, attempts_ = 0;
  bool raised_ = false;
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();  //!< the edge node, in the arm's base
  double yaw_ = 0.0;
  Phase phase_ = Phase::aim;

  const geometry::Pose& base() const {
    return robot_.profile().arms[static_cast<size_t>(arm_)].base_in_world;
  }

  // The edge node nearest the arm's base and the yaw that closes the pads along its normal.
  void aim() {
    const auto& cloth = task_.spec().cloth;
    const auto nodes = cloth_nodes(robot_, cloth);
    const Eigen::Vector2d base_xy = base().position.head<2>();
    const int e = towel_nearest_edge_middle(cloth, nodes, base_xy);
    const int n = towel_inner_neighbour(cloth, e);
    target_ = base().inverse().transform(nodes[static_cast<size_t>(e)]);
    const Eigen::Vector3d normal = base().orientation.inverse() *
                                   (nodes[static_cast<size_t>(n)] - nodes[static_cast<size_t>(e)]);
    const auto q0 = tool_down_quat(0.0);
    const Eigen::Vector3d c0 = Eigen::Quaterniond(q0[3], q0[0], q0[1], q0[2]) * closing_tcp_;
    yaw_ = wrap_half(std::atan2(normal.y(), normal.x()) - std::atan2(c0.y(), c0.x()));
  }

  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note) const {
    return single_arm_move_call(robot_.arm_names(), arm_, poses, note);
  }

  std::string gripper(double opening, const std::string& note) const {
    return single_arm_gripper_call(robot_.arm_names(), arm_, opening, note);
  }

  std::string finish(const std::string& problem) {
    phase_ = Phase::finished;
    if (!problem.empty())
      return give_up_call(problem, "a pinch of one edge node slips when the pads miss its equator");
    return done_call("the right gripper holds the red towel lifted clear of the table",
                     "pinched the middle of the edge nearest the right arm, pads straddling the "
                     "edge just above the table, in " +
                         std::to_string(attempts_) + " attempt(s)");
  }
};

}  // namespace

std::vector<int> towel_edge_middles(const ClothSpec& c) {
  const int n = c.count, m = n / 2;
  return {0 * n + m, (n - 1) * n + m, m * n + 0, m * n + (n - 1)};
}

int towel_inner_neighbour(const ClothSpec& c, int edge) {
  const int n = c.count, m = n / 2;
  int i = edge / n, j = edge % n;
  // One step towards the centre along the axis on which the node is at the border.
  if (i == 0 || i == n - 1)
    i += i == 0 ? 1 : -1;
  else
    j += j < m ? 1 : -1;
  return i * n + j;
}

int towel_nearest_edge_middle(const ClothSpec& c, const std::vector<Eigen::Vector3d>& nodes,
                              const Eigen::Vector2d& point) {
  int best = -1;
  double best_d = 1e18;
  for (const int e : towel_edge_middles(c)) {
    const double d = (nodes.at(static_cast<size_t>(e)).head<2>() - point).norm();
    if (d < best_d) best = e, best_d = d;
  }
  return best;
}

PickRedTowelTask::PickRedTowelTask(const json& spec, TaskInfo info) : Task(std::move(info), true) {
  TaskSpecReader r;
  try {
    auto& s = spec_;
    s.cloth = parse_cloth_spec(r.object(spec, "", "towel"), "towel.");
    const json &place = r.object(spec, "", "placement"), &rule = r.object(spec, "", "success");
    for (auto [key, value] : {std::pair{"x_low_m", &s.x_low},
                              {"x_high_m", &s.x_high},
                              {"y_low_m", &s.y_low},
                              {"y_high_m", &s.y_high},
                              {"yaw_abs_max_rad", &s.yaw_abs_max},
                              {"settle_s", &s.settle_s}})
      *value = r.number_or(place, "placement.", key, *value);
    {
      r.field = "noslip_iterations";
      const double n = r.number_or(spec, "", "noslip_iterations", s.noslip_iterations);
      if (n < 0 || n > 50 || n != std::floor(n))
        throw std::runtime_error("must be an integer in [0, 50]");
      s.noslip_iterations = static_cast<int>(n);
    }
    for (auto [key, value] : {std::pair{"lift_min_m", &s.lift_min_m},
                              {"closed_min_normalized", &s.closed_min_normalized}})
      *value = r.number_or(rule, "success.", key, *value);
    r.field = "placement";
    if (s.x_low > s.x_high || s.y_low > s.y_high || s.yaw_abs_max < 0 || s.settle_s < 0)
      throw std::runtime_error("needs low <= high, yaw_abs_max_rad >= 0 and settle_s >= 0");
    r.field = "success";
    if (s.lift_min_m <= 0 || s.closed_min_normalized < 0 || s.closed_min_normalized >= 1)
      throw std::runtime_error("needs lift_min_m > 0 and closed_min_normalized in [0, 1)");
    r.field = "oracle";
    oracle_ = spec.contains("oracle") ? spec["oracle"] : json::object();
    if (!oracle_.is_object()) throw std::runtime_error("is not an object");
  } catch (const std::exception& e) {
    r.fail(e);
  }
}

std::string PickRedTowelTask::objects_xml() const {
  std::string x = cloth_xml(spec_.cloth);
  if (spec_.noslip_iterations > 0)
    // Soft contacts let a pinched node creep down the pads under the hanging towel's weight
    // (measured: 6 mm over a 0.25 m lift); the no-slip pass stops the creep.
    x += "</worldbody><option noslip_iterations=\"" + std::to_string(spec_.noslip_iterations) +
         "\"/><worldbody>\n";
  return x;
}

void PickRedTowelTask::reset(SimRobot& robot, std::uint32_t seed) const {
  robot.reset();
  const auto& s = spec_;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(s.x_low, s.x_high), uy(s.y_low, s.y_high),
      uyaw(-s.yaw_abs_max, s.yaw_abs_max);
  geometry::Pose at;
  at.position = {ux(rng), uy(rng), 0.0};
  at.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(uyaw(rng), Eigen::Vector3d::UnitZ()));
  const std::mt19937 wrinkles = rng;
  place_cloth(robot, s.cloth, at, rng);
  // Wrinkles bent downwards would start inside the table: raise the towel until none does.
  if (const double low = cloth_lowest_z(robot, s.cloth); low < 0.0) {
    at.position.z() -= low;
    rng = wrinkles;
    place_cloth(robot, s.cloth, at, rng);
  }
  robot.hold(s.settle_s);  // the wrinkles sag onto the table
}

int PickRedTowelTask::right_arm(const SimRobot& robot) {
  const auto& names = robot.arm_names();
  const auto it = std::find(names.begin(), names.end(), "right");
  return it != names.end() ? static_cast<int>(it - names.begin())
                           : static_cast<int>(names.size()) - 1;
}

bool PickRedTowelTask::right_pads_on_towel(const SimRobot& robot) const {
  const std::string arm = robot.arm_names()[static_cast<size_t>(right_arm(robot))];
  const std::string prefix = spec_.cloth.name + "B";
  const auto touches = [&](const std::string& finger) {
    for (const auto& other : robot.contacts_of(arm + finger))
      if (other.rfind(prefix, 0) == 0) return true;
    return false;
  };
  return touches("_finger_a") && touches("_finger_b");
}

TaskCheck PickRedTowelTask::check(SimRobot& robot) const {
  const auto& s = spec_;
  TaskCheck c;
  c.has_criterion = true;
  const int arm = right_arm(robot);
  const double opening = robot.measure()[static_cast<size_t>(arm)].gripper_normalized;
  const bool pads = right_pads_on_towel(robot);
  const bool held = pads && opening > s.closed_min_normalized;
  const double lowest = cloth_lowest_z(robot, s.cloth);
  c.success = held && lowest >= s.lift_min_m;
  const double lift_share = std::clamp(lowest / s.lift_min_m, 0.0, 1.0);
  c.progress = c.success ? 1.0 : held ? std::min(0.3 + 0.7 * lift_share, 1.0 - 1e-9) : 0.0;
  c.details = {{"towel_lowest_z_m", lowest},
               {"right_pads_on_towel", pads},
               {"right_gripper_normalized", opening},
               {"held_by_right_gripper", held},
               {"lift_min_m", s.lift_min_m}};
  return c;
}

std::unique_ptr<Oracle> PickRedTowelTask::make_oracle(SimRobot& robot) const {
  return std::make_unique<PickTowelOracle>(*this, robot, oracle_);
}

std::vector<std::string> PickRedTowelTask::human_graspable() const {
  const auto& c = spec_.cloth;
  const int n = c.count;
  std::vector<std::string> out;
  for (const int e : towel_edge_middles(c)) out.push_back(cloth_node_name(c, e / n, e % n));
  for (const auto& [i, j] : {std::pair{0, 0}, {0, n - 1}, {n - 1, 0}, {n - 1, n - 1}})
    out.push_back(cloth_node_name(c, i, j));
  return out;
}

HumanScript PickRedTowelTask::human_script(SimRobot& robot, std::uint32_t /*seed*/) const {
  const auto& c = spec_.cloth;
  const auto nodes = cloth_nodes(robot, c);
  // The human stands across the table (+x): the edge middle furthest from the robot.
  int e = towel_edge_middles(c).front();
  for (const int k : towel_edge_middles(c))
    if (nodes[static_cast<size_t>(k)].x() > nodes[static_cast<size_t>(e)].x()) e = k;
  const Eigen::Vector3d node = nodes[static_cast<size_t>(e)];
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& p : nodes) centre += p / static_cast<double>(nodes.size());
  const double yaw = std::atan2(centre.y() - node.y(), centre.x() - node.x());  // fingers inwards
  const std::string body = cloth_node_name(c, e / c.count, e % c.count);
  const auto key = [&](Eigen::Vector3d p, double pitch, double t, std::string note) {
    HandKeyframe k;
    k.position = p;
    k.yaw = yaw;
    k.pitch = pitch;
    k.duration_s = t;
    k.note = std::move(note);
    return k;
  };
  const Eigen::Vector3d up(0, 0, 1), out(std::cos(yaw), std::sin(yaw), 0);
  HumanScript s;
  s.keyframes.push_back(key(node - 0.15 * out + 0.22 * up, 0.2, 2.0, "reach towards the towel"));
  s.keyframes.push_back(
      key(node + 0.08 * up, 0.5, 2.5, "hover over the middle of the towel's far edge"));
  auto pinch = key(node, 0.6, 2.0, "pinch the towel's edge between thumb and fingers");
  pinch.grasp = body;
  s.keyframes.push_back(pinch);
  s.keyframes.push_back(key(node + 0.30 * up, 0.4, 3.0, "lift the towel off the table"));
  s.keyframes.push_back(key(node + 0.32 * up, 0.4, 2.0, "hold the towel up, clear of the table"));
  auto lay = key(node + 0.02 * up, 0.5, 3.0, "lay the towel down again and let go");
  lay.release = true;
  s.keyframes.push_back(lay);
  s.keyframes.push_back(key(node - 0.15 * out + 0.25 * up, 0.2, 2.0, "withdraw the hand"));
  s.hold_end_s = 1.0;
  return s;
}

std::unique_ptr<Task> make_pick_red_towel(const json& spec, TaskInfo info) {
  return std::make_unique<PickRedTowelTask>(spec, std::move(info));
}

}  // namespace gptpolicy::sim::tasks
