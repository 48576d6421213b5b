#include "gptpolicy/sim/human_demonstrator.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <ostream>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/sim/hand_gestures.hpp"
#include "gptpolicy/sim/renderer.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Pinker than the table's wood (0.62 0.52 0.4) so that skin and table stay apart in the image.
constexpr const char* kSkin = kHumanSkinRgba;
constexpr const char* kSkinShade = kHumanSkinShadeRgba;
// The weld is stiff (timeconst at MuJoCo's 2 x timestep floor) so a carried body barely sags.
constexpr const char* kWeldSolref = "0.004 1";
constexpr double kReturnSpeed_mps = 0.35;

std::string num(double v) {
  std::ostringstream ss;
  ss.precision(6);
  ss << v;
  return ss.str();
}

std::string vec3(const Eigen::Vector3d& v) {
  return num(v.x()) + " " + num(v.y()) + " " + num(v.z());
}

std::string capsule(const std::string& name, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                    double radius, const char* rgba) {
  return "<geom name=\"" + name + "\" type=\"capsule\" fromto=\"" + vec3(a) + " " + vec3(b) +
         "\" size=\"" + num(radius) + "\" rgba=\"" + rgba +
         "\" friction=\"1 0.01 0.001\" condim=\"4\" mass=\"0.05\"/>";
}

// The camera's x (right) and y (up) axes for looking from pos at target, world up kept up.
std::string look_at(const Eigen::Vector3d& pos, const Eigen::Vector3d& target) {
  const Eigen::Vector3d forward = (target - pos).normalized();
  const Eigen::Vector3d right = forward.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d up = right.cross(forward);
  return vec3(right) + " " + vec3(up);
}

// Minimum-jerk progress (Flash & Hogan): zero velocity and acceleration at both ends.
double min_jerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
}

double wrap_angle(double a) { return std::remainder(a, 2.0 * M_PI); }

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }

// Removes the directory unless the render reaches its rename.
class TempDir {
 public:
  explicit TempDir(fs::path p) : path_(std::move(p)) {}
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

void write_json(const fs::path& file, const json& value) {
  std::ofstream out(file, std::ios::trunc);
  out << value.dump(2) << "\n";
  out.close();
  if (!out) throw std::runtime_error("demo human: cannot write " + file.string());
}

std::vector<double> arm_state(SimRobot& robot) {
  std::vector<double> q;
  for (const auto& m : robot.measure()) {
    for (Eigen::Index i = 0; i < m.joint_pos.size(); ++i) q.push_back(m.joint_pos[i]);
    q.push_back(m.gripper_normalized);
  }
  return q;
}

// Distance from p (geom frame) to a geom of that type and size; 0 inside. Shapes without a
// closed form here (mesh, plane, ...) count as their bounding sphere.
double geom_distance(int type, const mjtNum* size, double rbound, const Eigen::Vector3d& p) {
  switch (type) {
    case mjGEOM_BOX: {
      const Eigen::Vector3d h(size[0], size[1], size[2]);
      return (p - p.cwiseMax(-h).cwiseMin(h)).norm();
    }
    case mjGEOM_SPHERE:
      return std::max(0.0, p.norm() - size[0]);
    case mjGEOM_CAPSULE: {
      const Eigen::Vector3d axis(0.0, 0.0, std::clamp(p.z(), -size[1], size[1]));
      return std::max(0.0, (p - axis).norm() - size[0]);
    }
    case mjGEOM_CYLINDER:
      return std::hypot(std::max(0.0, std::hypot(p.x(), p.y()) - size[0]),
                        std::max(0.0, std::abs(p.z()) - size[1]));
    case mjGEOM_ELLIPSOID: {
      // Along the ray to the centre: exact on a sphere, an over-estimate elsewhere.
      const double scaled = p.cwiseQuotient(Eigen::Vector3d(size[0], size[1], size[2])).norm();
      return scaled <= 1.0 ? 0.0 : p.norm() * (1.0 - 1.0 / scaled);
    }
    default:
      return std::max(0.0, p.norm() - rbound);
  }
}

}  // namespace

double body_surface_distance(const mjModel* m, const mjData* d, int body,
                             const Eigen::Vector3d& point) {
  double best = std::numeric_limits<double>::infinity();
  for (int g = m->body_geomadr[body]; g >= 0 && g < m->body_geomadr[body] + m->body_geomnum[body];
       ++g) {
    if (m->geom_contype[g] == 0 && m->geom_conaffinity[g] == 0) continue;  // visual only
    const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> rot(d->geom_xmat + 9 * g);
    const Eigen::Vector3d local =
        rot.transpose() * (point - Eigen::Vector3d(d->geom_xpos[3 * g], d->geom_xpos[3 * g + 1],
                                                   d->geom_xpos[3 * g + 2]));
    best = std::min(best,
                    geom_distance(m->geom_type[g], m->geom_size + 3 * g, m->geom_rbound[g], local));
  }
  if (std::isfinite(best)) return best;
  return (Eigen::Vector3d(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]) - point)
      .norm();
}

std::string human_weld_name(const std::string& body) { return "human_grasp_" + body; }

HandKeyframe human_rest_pose() {
  HandKeyframe k;
  k.position = {0.6, 0.3, 0.15};
  k.yaw = M_PI;
  k.pitch = 0.15;
  return k;
}

Eigen::Quaterniond hand_orientation(double yaw, double pitch) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()));
}

std::string human_hand_xml(const std::vector<std::string>& graspable) {
  return human_hand_xml(graspable, {});
}

std::string human_hand_xml(const std::vector<std::string>& graspable,
                           const std::vector<std::string>& no_contact_bodies) {
  return human_hand_xml(graspable, no_contact_bodies, false);
}

std::string human_hand_xml(const std::vector<std::string>& graspable,
                           const std::vector<std::string>& no_contact_bodies, bool with_gestures) {
  // Hand frame: origin at the grasp point, x along the fingers, z up out of the back of the
  // hand. Fingers and thumb reach down beside a 4 cm cube to below its middle and stay within
  // 4 cm of its centre, so they fit the 2 cm gaps between the T shape's slots.
  const HandKeyframe rest = human_rest_pose();
  const Eigen::Quaterniond q = hand_orientation(rest.yaw, rest.pitch);
  std::string x = "<body name=\"" + std::string(kHumanHandBody) + "\" mocap=\"true\" pos=\"" +
                  vec3(rest.position) + "\" quat=\"" + num(q.w()) + " " + num(q.x()) + " " +
                  num(q.y()) + " " + num(q.z()) + "\">\n";
  x += "<geom name=\"human_palm\" type=\"box\" pos=\"-0.004 0 0.037\" size=\"0.04 0.038 0.011\" "
       "rgba=\"" +
       std::string(kSkin) + "\" friction=\"1 0.01 0.001\" condim=\"4\" mass=\"0.3\"/>\n";
  const double finger_y[] = {-0.027, -0.009, 0.009, 0.027};
  for (int i = 0; i < 4; ++i)
    x += capsule("human_finger" + std::to_string(i + 1), {0.034, finger_y[i], 0.034},
                 {0.029, finger_y[i], 0.004}, 0.0075, kSkin) +
         "\n";
  x +=
      capsule("human_thumb", {-0.036, -0.03, 0.032}, {-0.029, -0.004, 0.006}, 0.0085, kSkin) + "\n";
  x += capsule("human_forearm", {-0.05, 0, 0.05}, {-0.34, 0, 0.17}, 0.032, kSkinShade) + "\n";
  if (with_gestures) x += gesture_geoms_xml();
  x += "</body>\n";
  // Across the table from the robot, to the side, looking down at the workspace.
  const Eigen::Vector3d cam_pos(0.98, -0.72, 0.68), cam_target(0.32, 0.02, 0.0);
  x += "<camera name=\"" + std::string(kHumanViewCamera) + "\" pos=\"" + vec3(cam_pos) +
       "\" xyaxes=\"" + look_at(cam_pos, cam_target) + "\" fovy=\"44\"/>\n";
  // Equalities and exclusions are sections of their own: close the worldbody, open it again.
  x += "</worldbody>\n";
  if (!graspable.empty()) {
    x += "<equality>\n";
    for (const auto& b : graspable)
      x += "<weld name=\"" + human_weld_name(b) + "\" body1=\"" + kHumanHandBody + "\" body2=\"" +
           b + "\" active=\"false\" solref=\"" + kWeldSolref + "\"/>\n";
    x += "</equality>\n";
  }
  if (!no_contact_bodies.empty()) {
    x += "<contact>\n";
    for (const auto& b : no_contact_bodies)
      x += "<exclude body1=\"" + std::string(kHumanHandBody) + "\" body2=\"" + b + "\"/>\n";
    x += "</contact>\n";
  }
  x += "<worldbody>\n";
  return x;
}

std::vector<std::string> robot_body_names(const robot::RobotProfile& profile) {
  std::ifstream in(profile.mjcf);
  if (!in) throw std::runtime_error("demo human: cannot read " + profile.mjcf.string());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  const std::regex body("<body name=\"\\{arm\\}([^\"]*)\"");
  std::vector<std::string> out;
  for (const auto& mount : profile.arms)
    for (auto it = std::sregex_iterator(text.begin(), text.end(), body);
         it != std::sregex_iterator(); ++it)
      out.push_back(mount.name + (*it)[1].str());
  return out;
}

// ---------------------------------------------------------------------------------------------

HumanHandPlayer::HumanHandPlayer(SimRobot& robot, HumanScript script, double grasp_reach_m,
                                 double min_duration_s)
    : robot_(robot), script_(std::move(script)), reach_m_(grasp_reach_m) {
  const mjModel* m = robot_.model();
  const int hand = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
  if (hand < 0 || m->body_mocapid[hand] < 0)
    throw std::runtime_error("demo human: the scene has no mocap body \"" +
                             std::string(kHumanHandBody) + "\" (human_hand_xml)");
  mocap_ = m->body_mocapid[hand];
  if (script_.keyframes.empty()) throw std::runtime_error("human script: keyframes: is empty");
  if (!std::isfinite(script_.hold_end_s) || script_.hold_end_s < 0 || script_.hold_end_s > 60)
    throw std::runtime_error("human script: hold_end_s: must be in [0, 60]");
  if (!std::isfinite(grasp_reach_m) || grasp_reach_m <= 0)
    throw std::runtime_error("human script: grasp reach must be positive");
  for (std::size_t i = 0; i < script_.keyframes.size(); ++i) {
    const auto& k = script_.keyframes[i];
    const std::string where = "human script: keyframes[" + std::to_string(i) + "].";
    if (!finite(k.position) || k.position.cwiseAbs().maxCoeff() > 3.0)
      throw std::runtime_error(where + "position: must be finite, within 3 m of the origin");
    if (!std::isfinite(k.yaw) || !std::isfinite(k.pitch) || std::abs(k.pitch) > M_PI / 2)
      throw std::runtime_error(where + "yaw/pitch: must be finite, |pitch| <= pi/2");
    if (!std::isfinite(k.duration_s) || k.duration_s < 0.05 || k.duration_s > 60)
      throw std::runtime_error(where + "duration_s: must be in [0.05, 60]");
  }
  start_s_ = robot_.now();
  const HandKeyframe rest = human_rest_pose();
  double t = 0.0;
  segments_.push_back({rest, rest, 0.0, kLeadIn_s, -1});
  t = kLeadIn_s;
  HandKeyframe from = rest;
  for (std::size_t i = 0; i < script_.keyframes.size(); ++i) {
    const auto& k = script_.keyframes[i];
    segments_.push_back({from, k, t, t + k.duration_s, static_cast<int>(i)});
    if (!k.note.empty())
      notes_.push_back({t, !k.grasp.empty() ? "grasp" : (k.release ? "release" : "move"), k.note});
    t += k.duration_s;
    from = k;
  }
  const double back = std::max(1.0, (rest.position - from.position).norm() / kReturnSpeed_mps);
  segments_.push_back({from, rest, t, t + back, -1});
  notes_.push_back({t, "move", "return the hand to rest"});
  t += back;
  duration_s_ = std::max(t + script_.hold_end_s, min_duration_s);
  set_hand(0.0);
  mj_forward(robot_.model(), robot_.data());
}

double HumanHandPlayer::time_s() const { return robot_.now() - start_s_; }

HandKeyframe HumanHandPlayer::pose_at(double t_s) const {
  const Segment* s = &segments_.back();
  for (const auto& seg : segments_)
    if (t_s < seg.end_s) {
      s = &seg;
      break;
    }
  const double u = t_s >= s->end_s ? 1.0 : min_jerk((t_s - s->start_s) / (s->end_s - s->start_s));
  HandKeyframe p = s->to;
  p.position = s->from.position + u * (s->to.position - s->from.position);
  p.yaw = s->from.yaw + u * wrap_angle(s->to.yaw - s->from.yaw);
  p.pitch = s->from.pitch + u * (s->to.pitch - s->from.pitch);
  return p;
}

void HumanHandPlayer::set_hand(double t_s) {
  const HandKeyframe p = pose_at(t_s);
  const Eigen::Quaterniond q = hand_orientation(p.yaw, p.pitch);
  mjData* d = robot_.data();
  for (int i = 0; i < 3; ++i) d->mocap_pos[3 * mocap_ + i] = p.position[i];
  d->mocap_quat[4 * mocap_ + 0] = q.w();
  d->mocap_quat[4 * mocap_ + 1] = q.x();
  d->mocap_quat[4 * mocap_ + 2] = q.y();
  d->mocap_quat[4 * mocap_ + 3] = q.z();
}

void HumanHandPlayer::arrive(const Segment& s) {
  const HandKeyframe& k = script_.keyframes[static_cast<std::size_t>(s.keyframe)];
  // MuJoCo 2.2.2 keeps eq_active and eq_data in mjModel; this scene's model is the robot's own.
  mjModel* m = const_cast<mjModel*>(robot_.model());
  mjData* d = robot_.data();
  mj_forward(m, d);
  if (k.release) {
    for (const auto& b : held_) {
      const int eq = mj_name2id(m, mjOBJ_EQUALITY, human_weld_name(b).c_str());
      if (eq >= 0) m->eq_active[eq] = 0;
      HandGraspEvent e;
      e.t_s = s.end_s;
      e.body = b;
      e.release = true;
      events_.push_back(e);
    }
    held_.clear();
  }
  if (k.grasp.empty()) return;
  HandGraspEvent e;
  e.t_s = s.end_s;
  e.body = k.grasp;
  const int body = mj_name2id(m, mjOBJ_BODY, k.grasp.c_str());
  const int hand = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
  const int eq = mj_name2id(m, mjOBJ_EQUALITY, human_weld_name(k.grasp).c_str());
  if (body < 0 || eq < 0) {
    e.why = body < 0 ? "the scene has no body \"" + k.grasp + "\""
                     : "\"" + k.grasp + "\" is not among the task's human_graspable bodies";
    events_.push_back(e);
    return;
  }
  const Eigen::Vector3d hand_pos(d->xpos + 3 * hand);
  e.distance_m = body_surface_distance(m, d, body, hand_pos);
  if (e.distance_m > reach_m_) {
    e.why = "out of reach: its surface is " + num(e.distance_m) +
            " m from the grasp point (reach " + num(reach_m_) + " m)";
    events_.push_back(e);
    return;
  }
  // The weld keeps the body where it is relative to the hand: pose of body2 in body1's frame
  // (eq_data, mjNEQDATA = 11: anchor 3, relpos 3, relquat 4, torquescale 1).
  mjtNum neg[4], rel_pos[3], rel_quat[4], diff[3];
  mju_negQuat(neg, d->xquat + 4 * hand);
  mju_sub3(diff, d->xpos + 3 * body, d->xpos + 3 * hand);
  mju_rotVecQuat(rel_pos, diff, neg);
  mju_mulQuat(rel_quat, neg, d->xquat + 4 * body);
  mjtNum* data = m->eq_data + static_cast<std::ptrdiff_t>(eq) * mjNEQDATA;
  mju_zero3(data);
  mju_copy3(data + 3, rel_pos);
  mju_copy4(data + 6, rel_quat);
  data[10] = 1.0;
  m->eq_active[eq] = 1;
  e.taken = true;
  if (std::find(held_.begin(), held_.end(), k.grasp) == held_.end()) held_.push_back(k.grasp);
  events_.push_back(e);
}

void HumanHandPlayer::follow(double t_s) {
  while (next_arrival_ < segments_.size() && segments_[next_arrival_].end_s <= t_s + 1e-9) {
    if (segments_[next_arrival_].keyframe >= 0) arrive(segments_[next_arrival_]);
    ++next_arrival_;
  }
  set_hand(t_s + robot_.timestep());  // where the hand is at the end of the next step
}

void HumanHandPlayer::advance_to(double t_s) {
  const double dt = robot_.timestep();
  for (;;) {
    const double t = time_s();
    follow(t);
    if (t + 0.5 * dt > t_s) break;
    robot_.step(1);
  }
  set_hand(time_s());
  mj_forward(robot_.model(), robot_.data());
}

// ---------------------------------------------------------------------------------------------

HumanDemoResult render_human_demo(const Task& task, const robot::RobotProfile& profile,
                                  const HumanDemoOptions& options, const fs::path& dir) {
  if (!task.has_human_demo())
    throw std::invalid_argument("task " + task.id() + " has no scripted human demonstration");
  if (!options.encode_video) throw std::invalid_argument("demo human: no video encoder given");
  if (!std::isfinite(options.fps) || options.fps <= 0 || options.fps > 60)
    throw std::invalid_argument("demo human: fps must be in (0, 60]");
  if (options.width <= 0 || options.height <= 0 || options.width > 640 || options.height > 480)
    throw std::invalid_argument("demo human: the image must fit 640 x 480");
  std::error_code ec;
  if (fs::exists(dir, ec) && (!fs::is_directory(dir, ec) || !fs::is_empty(dir, ec)))
    throw std::invalid_argument("demo human: " + dir.string() + " exists and is not empty");
  const fs::path parent = dir.parent_path().empty() ? fs::path(".") : dir.parent_path();
  fs::create_directories(parent, ec);
  const fs::path tmp =
      parent / ("." + dir.filename().string() + ".human-" + std::to_string(::getpid()));
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp / ".parts", ec);
  if (ec)
    throw std::runtime_error("demo human: cannot create " + tmp.string() + ": " + ec.message());
  TempDir guard(tmp);

  SimOptions so;
  so.cameras = false;  // only the human view is filmed, by a renderer of its own
  SimRobot robot(
      profile,
      task.objects_xml() + human_hand_xml(task.human_graspable(), robot_body_names(profile)), so);
  task.reset(robot, options.seed);
  HumanHandPlayer player(robot, task.human_script(robot, options.seed), options.grasp_reach_m,
                         options.min_duration_s);
  const int camera = mj_name2id(robot.model(), mjOBJ_CAMERA, kHumanViewCamera);
  Renderer renderer(robot.model(), options.width, options.height);

  if (options.progress)
    *options.progress << "demo human: " << task.id() << " seed " << options.seed << " on "
                      << profile.name << ": " << player.duration_s() << " s at " << options.fps
                      << " fps\n";
  const std::vector<double> q0 = arm_state(robot);
  std::vector<double> q_prev = q0;
  double travel = 0.0, deviation = 0.0;
  const int frames = std::max(1, static_cast<int>(std::lround(player.duration_s() * options.fps)));
  std::vector<fs::path> jpegs;
  for (int k = 0; k < frames; ++k) {
    if (interrupt::requested()) throw std::runtime_error("demo human: interrupted");
    player.advance_to(k / options.fps);
    const std::vector<double> q = arm_state(robot);
    for (std::size_t i = 0; i < q.size(); ++i) {
      travel += std::abs(q[i] - q_prev[i]);
      deviation = std::max(deviation, std::abs(q[i] - q0[i]));
    }
    q_prev = q;
    char name[32];
    std::snprintf(name, sizeof name, "%06d.jpg", k);
    const fs::path file = tmp / ".parts" / name;
    const auto bytes = perception::encode_jpeg(renderer.render(robot.data(), camera), 90);
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw std::runtime_error("demo human: cannot write " + file.string());
    jpegs.push_back(file);
    if (options.progress && (k + 1) % std::max(1, frames / 10) == 0)
      *options.progress << "demo human: frame " << k + 1 << " of " << frames << "\n";
  }
  if (options.progress) *options.progress << "demo human: encoding " << frames << " frames\n";
  const std::string encode_error = options.encode_video(jpegs, options.fps, tmp / "human.mp4");
  if (!encode_error.empty())
    throw std::runtime_error("demo human: encoding failed: " + encode_error);
  fs::remove_all(tmp / ".parts", ec);
  if (interrupt::requested()) throw std::runtime_error("demo human: interrupted");

  HumanDemoResult r;
  // What the task's checker says of the scene the human left (the arms never moved).
  const TaskCheck check = task.check(robot);
  r.duration_s = frames / options.fps;
  r.frames = frames;
  json notes = json::array(), stages = json::array(), grasps = json::array();
  for (const auto& n : player.notes()) {
    notes.push_back({{"t_s", n.t_s}, {"note", n.note}});
    stages.push_back({{"t_s", n.t_s}, {"tool", n.tool}, {"note", n.note}});
  }
  for (const auto& e : player.events()) {
    json g = {{"t_s", e.t_s}, {"body", e.body}, {"action", e.release ? "release" : "grasp"}};
    if (!e.release) {
      g["taken"] = e.taken;
      g["distance_m"] = e.distance_m;
      if (!e.taken) {
        g["why"] = e.why;
        r.missed.push_back(e.body);
        r.warnings.push_back("missed grasp of " + e.body + " at " + num(e.t_s) + " s: " + e.why);
      } else if (std::find(r.grasped.begin(), r.grasped.end(), e.body) == r.grasped.end()) {
        r.grasped.push_back(e.body);
      }
    }
    grasps.push_back(g);
  }
  if (r.duration_s > 30.0 + 1e-9)
    r.warnings.push_back("the demonstration lasts " + num(r.duration_s) + " s, over 30 s");
  r.manifest = {{"task", task.id()},
                {"seed", options.seed},
                {"robot", profile.name},
                {"camera", kHumanViewCamera},
                {"video", "human.mp4"},
                {"stages", "stages.json"},
                {"width", options.width},
                {"height", options.height},
                {"fps", options.fps},
                {"duration_s", r.duration_s},
                {"frames", frames},
                {"grasp_reach_m", options.grasp_reach_m},
                {"notes", notes},
                {"grasps", grasps},
                {"grasped", r.grasped},
                {"missed", r.missed},
                {"task_check",
                 {{"has_criterion", check.has_criterion},
                  {"success", check.success},
                  {"progress", check.progress}}},
                {"arm_joint_travel_rad", travel},
                {"arm_joint_max_deviation_rad", deviation},
                {"warnings", r.warnings}};
  write_json(tmp / "stages.json", stages);
  write_json(tmp / "human.json", r.manifest);
  // The directory appears whole or not at all; an empty one given is replaced.
  if (fs::exists(dir, ec)) fs::remove(dir, ec);
  fs::rename(tmp, dir, ec);
  if (ec)
    throw std::runtime_error("demo human: cannot rename " + tmp.string() + " to " + dir.string() +
                             ": " + ec.message());
  guard.release();
  r.video = dir / "human.mp4";
  return r;
}

}  // namespace gptpolicy::sim
