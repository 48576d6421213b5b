#include "gptpolicy/sim/sim_robot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "gptpolicy/interrupt.hpp"

namespace gptpolicy::sim {
namespace {

int require_id(const mjModel* m, int type, const std::string& name) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("simulator: the scene has no \"" + name + "\"");
  return id;
}

geometry::Pose site_pose(const mjModel*, const mjData* d, int site) {
  Eigen::Matrix3d r;
  for (int i = 0; i < 9; ++i) r(i / 3, i % 3) = d->site_xmat[9 * site + i];
  geometry::Pose p;
  p.position = Eigen::Vector3d(d->site_xpos + 3 * site);
  p.orientation = Eigen::Quaterniond(r).normalized();
  return p;
}

robot::Fault fault(std::string code, std::string message, std::string arm = {}) {
  return {std::move(code), std::move(message), std::move(arm)};
}

// How far each joint of q lies outside its limits (0 inside).
Eigen::VectorXd limit_excess(const kinematics::ArmModel& model, const Eigen::VectorXd& q) {
  const auto& l = model.limits();
  return (l.lower - q).cwiseMax(q - l.upper).cwiseMax(0.0);
}

// A sample outside the joint limits is accepted only on the way back inside after a contact:
// the start within the tolerance (or the measured joints themselves, for a recovery move) and
// no joint farther out than at the sample before.
std::optional<std::string> limit_violation(const kinematics::ArmModel& model,
                                           const std::vector<Eigen::VectorXd>& samples, size_t k,
                                           const Eigen::VectorXd& measured, double tolerance) {
  const Eigen::VectorXd out = limit_excess(model, samples[k]);
  if (out.maxCoeff() <= 1e-6) return std::nullopt;
  if (k == 0) {
    const bool at_measured = measured.size() == samples[0].size() &&
                             (samples[0] - measured).cwiseAbs().maxCoeff() <= 1e-6;
    if (out.maxCoeff() <= tolerance + 1e-9 || at_measured) return std::nullopt;
    return "starts " + std::to_string(out.maxCoeff()) +
           " rad outside a joint limit, away from the measured joints";
  }
  const Eigen::VectorXd before = limit_excess(model, samples[k - 1]);
  for (Eigen::Index j = 0; j < out.size(); ++j)
    if (out[j] > 1e-6 && out[j] > before[j] + 1e-9)
      return "violates a joint limit (joint " + std::to_string(j + 1) + ", " +
             std::to_string(out[j]) + " rad outside)";
  return std::nullopt;
}

}  // namespace

SimRobot::SimRobot(robot::RobotProfile profile, const std::string& objects_xml, SimOptions options)
    : profile_(std::move(profile)), options_(options) {
  install_mujoco_handlers();
  model_ = SimModel::from_xml(build_scene_xml(profile_, objects_xml, profile_.scene));
  const mjModel* m = model_->get();
  data_.reset(mj_makeData(m));
  good_qpos_.resize(static_cast<size_t>(m->nq));
  good_act_.resize(static_cast<size_t>(m->na));
  for (const auto& mount : profile_.arms) {
    Arm a;
    a.name = mount.name;
    for (int j = 1; j <= profile_.model.dof(); ++j) {
      const std::string jn = mount.name + "_joint" + std::to_string(j);
      const int jid = require_id(m, mjOBJ_JOINT, jn);
      a.qpos.push_back(m->jnt_qposadr[jid]);
      a.dof.push_back(m->jnt_dofadr[jid]);
      a.actuator.push_back(require_id(m, mjOBJ_ACTUATOR, jn));
    }
    const int fid = require_id(m, mjOBJ_JOINT, mount.name + "_finger_a");
    a.finger_qpos = m->jnt_qposadr[fid];
    a.finger_dof = m->jnt_dofadr[fid];
    a.gripper_actuator = require_id(m, mjOBJ_ACTUATOR, mount.name + "_gripper");
    a.tcp_site = require_id(m, mjOBJ_SITE, mount.name + "_tcp");
    a.target = profile_.home_joints;
    // The arm template is instantiated under "<arm>_base" (a child of the world, or of a mobile
    // body): every body of the arm lies in its subtree.
    a.base_body = require_id(m, mjOBJ_BODY, mount.name + "_base");
    names_.push_back(a.name);
    arms_.push_back(std::move(a));
  }
  arm_of_body_.assign(static_cast<size_t>(m->nbody), -1);
  for (int b = 1; b < m->nbody; ++b)
    for (int up = b; up > 0; up = m->body_parentid[up])
      for (size_t i = 0; i < arms_.size(); ++i)
        if (arms_[i].base_body == up) arm_of_body_[static_cast<size_t>(b)] = static_cast<int>(i);
  if (profile_.body) {
    for (const auto& j : profile_.body->joints) {
      const int jid = require_id(m, mjOBJ_JOINT, j.name);
      body_.qpos.push_back(m->jnt_qposadr[jid]);
      body_.dof.push_back(m->jnt_dofadr[jid]);
      body_.actuator.push_back(require_id(m, mjOBJ_ACTUATOR, j.name));
    }
    body_.target = profile_.body->home();
  }
  // A profile that names its cameras gets exactly those (a typo is an error); the default
  // list takes what the scene has.
  const bool named = profile_.resolved.is_object() && profile_.resolved.contains("cameras");
  for (const auto& cam : profile_.cameras) {
    const int id = mj_name2id(m, mjOBJ_CAMERA, cam.c_str());
    if (id >= 0)
      cameras_.emplace_back(cam, id);
    else if (named)
      throw std::runtime_error("simulator: the scene has no camera \"" + cam +
                               "\" (robot profile cameras.names)");
  }
  width_ = options_.image_width > 0 ? options_.image_width : profile_.image_width;
  height_ = options_.image_height > 0 ? options_.image_height : profile_.image_height;
  if (options_.cameras) renderer_ = std::make_unique<Renderer>(m, width_, height_);
  initial_eq_active_.assign(m->eq_active, m->eq_active + m->neq);
  initial_contype_.assign(m->geom_contype, m->geom_contype + m->ngeom);
  initial_conaffinity_.assign(m->geom_conaffinity, m->geom_conaffinity + m->ngeom);
  initial_group_.assign(m->geom_group, m->geom_group + m->ngeom);
  reset();
}

SimRobot::~SimRobot() = default;

void SimRobot::reset() {
  const mjModel* m = model_->get();
  // MuJoCo 2.2.2 keeps weld switches in the model, and the hand's gestures switch geoms there:
  // an episode starts from the compiled ones, whatever the last one left.
  mjModel* mm = const_cast<mjModel*>(m);
  std::copy(initial_eq_active_.begin(), initial_eq_active_.end(), mm->eq_active);
  std::copy(initial_contype_.begin(), initial_contype_.end(), mm->geom_contype);
  std::copy(initial_conaffinity_.begin(), initial_conaffinity_.end(), mm->geom_conaffinity);
  std::copy(initial_group_.begin(), initial_group_.end(), mm->geom_group);
  mj_resetData(m, data_.get());
  steps_ = 0;
  monitor_ = nullptr;
  actor_ = nullptr;
  marks_.clear();
  if (profile_.body) set_body_joints(profile_.body->home());
  for (size_t i = 0; i < arms_.size(); ++i) {
    arms_[i].gripper_command = arms_[i].gripper_reference = 1.0;
    arms_[i].gripper_contact = false;
    set_arm_joints(static_cast<int>(i), profile_.home_joints);
  }
  mj_forward(m, data_.get());
}

void SimRobot::set_body_joints(const Eigen::VectorXd& b) {
  if (!profile_.body || b.size() != static_cast<Eigen::Index>(body_.qpos.size()))
    throw std::invalid_argument("simulator: body joints need one value per body joint");
  for (size_t k = 0; k < body_.qpos.size(); ++k) {
    data_->qpos[body_.qpos[k]] = b[static_cast<Eigen::Index>(k)];
    data_->qvel[body_.dof[k]] = 0.0;
  }
  body_.target = b;
  apply_references();
  mj_forward(model_->get(), data_.get());
  for (int d : body_.dof) data_->qfrc_applied[d] = data_->qfrc_bias[d];
}

Eigen::VectorXd SimRobot::body_joints() const {
  Eigen::VectorXd b(static_cast<Eigen::Index>(body_.qpos.size()));
  for (size_t k = 0; k < body_.qpos.size(); ++k)
    b[static_cast<Eigen::Index>(k)] = data_->qpos[body_.qpos[k]];
  return b;
}

std::optional<robot::BodyMeasurement> SimRobot::measure_body() {
  if (!profile_.body) return std::nullopt;
  robot::BodyMeasurement out;
  out.position = body_joints();
  out.velocity.resize(static_cast<Eigen::Index>(body_.dof.size()));
  for (size_t k = 0; k < body_.dof.size(); ++k)
    out.velocity[static_cast<Eigen::Index>(k)] = data_->qvel[body_.dof[k]];
  out.stamp_s = data_->time;
  return out;
}

std::vector<geometry::Pose> SimRobot::arm_mounts() const {
  std::vector<geometry::Pose> out;
  for (const auto& a : arms_) out.push_back(base_pose(a));
  return out;
}

void SimRobot::set_arm_joints(int index, const Eigen::VectorXd& q) {
  Arm& a = arms_.at(static_cast<size_t>(index));
  for (size_t k = 0; k < a.qpos.size(); ++k) {
    data_->qpos[a.qpos[k]] = q[static_cast<Eigen::Index>(k)];
    data_->qvel[a.dof[k]] = 0.0;
  }
  a.target = q;
  const double f = a.gripper_reference * profile_.gripper_travel_m;
  data_->qpos[a.finger_qpos] = f;
  data_->qpos[a.finger_qpos + 1] = f;  // finger_b follows finger_a in the model
  apply_references();
  mj_forward(model_->get(), data_.get());
  for (const auto& arm : arms_)
    for (int d : arm.dof) data_->qfrc_applied[d] = data_->qfrc_bias[d];
  for (int d : body_.dof) data_->qfrc_applied[d] = data_->qfrc_bias[d];
}

void SimRobot::set_body_pose(const std::string& body, const geometry::Pose& pose) {
  const mjModel* m = model_->get();
  const int b = require_id(m, mjOBJ_BODY, body);
  const int j = m->body_jntadr[b];
  if (j < 0 || m->jnt_type[j] != mjJNT_FREE)
    throw std::runtime_error("simulator: body \"" + body + "\" has no free joint");
  double* q = data_->qpos + m->jnt_qposadr[j];
  q[0] = pose.position.x();
  q[1] = pose.position.y();
  q[2] = pose.position.z();
  q[3] = pose.orientation.w();
  q[4] = pose.orientation.x();
  q[5] = pose.orientation.y();
  q[6] = pose.orientation.z();
  std::fill_n(data_->qvel + m->jnt_dofadr[j], 6, 0.0);
  mj_forward(m, data_.get());
}

BodyTruth SimRobot::body(const std::string& name) const {
  const int b = require_id(model_->get(), mjOBJ_BODY, name);
  BodyTruth t;
  t.name = name;
  t.pose.position = Eigen::Vector3d(data_->xpos + 3 * b);
  t.pose.orientation = Eigen::Quaterniond(data_->xquat[4 * b], data_->xquat[4 * b + 1],
                                          data_->xquat[4 * b + 2], data_->xquat[4 * b + 3]);
  return t;
}

std::vector<std::string> SimRobot::contacts_of(const std::string& name) const {
  const mjModel* m = model_->get();
  const int b = require_id(m, mjOBJ_BODY, name);
  std::vector<std::string> out;
  for (int i = 0; i < data_->ncon; ++i) {
    const int b1 = m->geom_bodyid[data_->contact[i].geom1];
    const int b2 = m->geom_bodyid[data_->contact[i].geom2];
    const int other = b1 == b ? b2 : (b2 == b ? b1 : -1);
    if (other < 0) continue;
    const char* n = mj_id2name(m, mjOBJ_BODY, other);
    const std::string s = n ? n : "world";
    if (std::find(out.begin(), out.end(), s) == out.end()) out.push_back(s);
  }
  return out;
}

void SimRobot::apply_references() {
  for (size_t k = 0; k < body_.actuator.size(); ++k)
    data_->ctrl[body_.actuator[k]] = body_.target[static_cast<Eigen::Index>(k)];
  for (const auto& a : arms_) {
    for (size_t k = 0; k < a.actuator.size(); ++k)
      data_->ctrl[a.actuator[k]] = a.target[static_cast<Eigen::Index>(k)];
    data_->ctrl[a.gripper_actuator] = a.gripper_reference * profile_.gripper_travel_m;
  }
}

void SimRobot::physics_step() {
  const mjModel* m = model_->get();
  mjData* d = data_.get();
  std::copy_n(d->qpos, m->nq, good_qpos_.data());
  std::copy_n(d->act, m->na, good_act_.data());
  good_time_ = d->time;
  try {
    mj_step(m, d);
  } catch (const SimulatorError&) {
    recover();
    throw;
  }
  ++steps_;
  // MuJoCo resets the state after a bad qpos / qvel / qacc and counts a warning; that is a fault.
  if (std::string warning = take_physics_warnings(d); !warning.empty()) {
    recover();
    throw SimulatorError("simulator_warning", warning);
  }
  // Gravity compensation as the real arms run it (MuJoCo 2.2.2 has no gravcomp): the bias
  // forces of this state are applied at the next step.
  for (const auto& a : arms_)
    for (int d : a.dof) data_->qfrc_applied[d] = data_->qfrc_bias[d];
  for (int d : body_.dof) data_->qfrc_applied[d] = data_->qfrc_bias[d];
  if (actor_) actor_->step(*this);
  if (monitor_) monitor_(*this);
  if (safety_monitor_ && steps_ % static_cast<std::uint64_t>(steps_per_tick()) == 0) safety_tick();
  if (observer_ && data_->time + 1e-12 >= observer_next_) {
    observer_next_ += observer_period_;
    observer_(*this);
  }
}

// The state of before the failed step, at rest, without external forces, the references at the
// arms: no jump back to MuJoCo's reset pose, and no second blow-up from the same cause.
void SimRobot::recover() {
  const mjModel* m = model_->get();
  mjData* d = data_.get();
  d->pstack = 0;  // an error thrown out of mj_step leaves its stack frames allocated
  std::copy_n(good_qpos_.data(), m->nq, d->qpos);
  std::copy_n(good_act_.data(), m->na, d->act);
  std::fill_n(d->qvel, m->nv, 0.0);
  std::fill_n(d->qfrc_applied, m->nv, 0.0);
  std::fill_n(d->xfrc_applied, 6 * m->nbody, 0.0);
  d->time = good_time_;
  mj_forward(m, d);
  take_physics_warnings(d);
  stop();
  for (const auto& a : arms_)
    for (int k : a.dof) d->qfrc_applied[k] = d->qfrc_bias[k];
  for (int k : body_.dof) d->qfrc_applied[k] = d->qfrc_bias[k];
}

int SimRobot::arm_arm_contacts() const {
  const mjModel* m = model_->get();
  int n = 0;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& c = data_->contact[i];
    if (c.dist > 0.0) continue;  // within a margin, not touching
    const int a = arm_of_body_[static_cast<size_t>(m->geom_bodyid[c.geom1])];
    const int b = arm_of_body_[static_cast<size_t>(m->geom_bodyid[c.geom2])];
    n += a >= 0 && b >= 0 && a != b;
  }
  return n;
}

void SimRobot::safety_tick() {
  safety::TickMeasurement t;
  t.time_s = data_->time;
  for (const auto& a : arms_) t.joints.push_back(joints(a));
  t.arm_arm_contacts = arm_arm_contacts();
  t.human_in_workspace = human_in_workspace();
  if (executing_ && safety_interventions_ && !safety_stop_) {
    safety_stop_ = safety_monitor_->check(t);
  } else {
    safety_monitor_->observe(t);
  }
}

void SimRobot::set_observer(double period_s, std::function<void(SimRobot&)> observer) {
  observer_period_ = period_s > 0.0 ? period_s : 0.0;
  observer_ = period_s > 0.0 ? std::move(observer) : nullptr;
  observer_next_ = data_->time + observer_period_;
}

void SimRobot::step(int steps) {
  apply_references();
  for (int i = 0; i < steps; ++i) physics_step();
}

void SimRobot::hold(double seconds) { step(static_cast<int>(std::lround(seconds / timestep()))); }

void SimRobot::stop() {
  if (!body_.qpos.empty()) body_.target = body_joints();
  for (auto& a : arms_) {
    a.target = joints(a);
    a.gripper_reference = finger(a) / profile_.gripper_travel_m;
  }
  apply_references();
}

Eigen::VectorXd SimRobot::joints(const Arm& a) const {
  Eigen::VectorXd q(static_cast<Eigen::Index>(a.qpos.size()));
  for (size_t k = 0; k < a.qpos.size(); ++k)
    q[static_cast<Eigen::Index>(k)] = data_->qpos[a.qpos[k]];
  return q;
}

Eigen::VectorXd SimRobot::velocities(const Arm& a) const {
  Eigen::VectorXd v(static_cast<Eigen::Index>(a.dof.size()));
  for (size_t k = 0; k < a.dof.size(); ++k) v[static_cast<Eigen::Index>(k)] = data_->qvel[a.dof[k]];
  return v;
}

double SimRobot::finger(const Arm& a) const { return data_->qpos[a.finger_qpos]; }

geometry::Pose SimRobot::base_pose(const Arm& a) const {
  const int b = a.base_body;
  geometry::Pose p;
  p.position = Eigen::Vector3d(data_->xpos + 3 * b);
  p.orientation = Eigen::Quaterniond(data_->xquat[4 * b], data_->xquat[4 * b + 1],
                                     data_->xquat[4 * b + 2], data_->xquat[4 * b + 3])
                      .normalized();
  return p;
}

geometry::Pose SimRobot::tcp_in_base(const Arm& a) const {
  return base_pose(a).inverse() * site_pose(model_->get(), data_.get(), a.tcp_site);
}

Eigen::VectorXd SimRobot::joint_target(int arm) const {
  if (arm < 0 || arm >= static_cast<int>(arms_.size()))
    throw std::out_of_range("no arm " + std::to_string(arm));
  return arms_[static_cast<size_t>(arm)].target;
}

std::vector<robot::ArmMeasurement> SimRobot::measure() {
  std::vector<robot::ArmMeasurement> out;
  const double travel = profile_.gripper_travel_m;
  for (const auto& a : arms_) {
    robot::ArmMeasurement s;
    s.arm = a.name;
    s.joint_pos = joints(a);
    s.joint_vel = velocities(a);
    s.joint_torque.resize(static_cast<Eigen::Index>(a.dof.size()));
    for (size_t k = 0; k < a.dof.size(); ++k)
      s.joint_torque[static_cast<Eigen::Index>(k)] =
          data_->qfrc_actuator[a.dof[k]] + data_->qfrc_applied[a.dof[k]];
    s.tcp = tcp_in_base(a);
    s.gripper_normalized = std::clamp(finger(a) / travel, 0.0, 1.0);
    s.gripper_m = s.gripper_normalized * profile_.gripper_opening_m;
    s.gripper_command_normalized = a.gripper_command;
    s.gripper_velocity = data_->qvel[a.finger_dof] / travel;
    s.gripper_torque = data_->actuator_force[a.gripper_actuator];
    s.gripper_contact = a.gripper_contact;
    s.stamp_s = data_->time;
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<robot::CameraFrame> SimRobot::capture() {
  std::vector<robot::CameraFrame> out;
  if (!renderer_) return out;
  for (const auto& [name, id] : cameras_) {
    robot::CameraFrame f;
    f.camera = name;
    if (depth_) f.depth.emplace();
    f.image = renderer_->render(data_.get(), id, f.depth ? &*f.depth : nullptr);
    f.model = renderer_->camera_model(data_.get(), id);
    f.capture_s = data_->time;
    out.push_back(std::move(f));
  }
  return out;
}

int SimRobot::steps_per_tick() const {
  return std::max(
      1, static_cast<int>(std::lround(1.0 / profile_.motion.sampling.rate_hz / timestep())));
}

std::optional<robot::Fault> SimRobot::check_plan(
    const motion::Plan& plan, std::vector<std::vector<Eigen::VectorXd>>& streams) const {
  // Defence in depth: the planner checked this plan, and the backend checks it again.
  if (!plan.accepted) return fault("invalid_trajectory", "the plan was not accepted");
  if (plan.arms.size() != arms_.size())
    return fault("invalid_trajectory", "the plan has " + std::to_string(plan.arms.size()) +
                                           " arms, the robot " + std::to_string(arms_.size()));
  if (!std::isfinite(plan.duration_s) || plan.duration_s < 0.0 ||
      !std::isfinite(plan.final_hold_s) || plan.final_hold_s < 0.0 ||
      !std::isfinite(plan.start_delay_s) || plan.start_delay_s < 0.0)
    return fault("invalid_trajectory", "durations must be finite and not negative");
  if (profile_.motion.max_playback_s > 0.0 &&
      plan.start_delay_s + plan.duration_s > profile_.motion.max_playback_s)
    return fault("invalid_trajectory",
                 "the reference would play for " +
                     std::to_string(plan.start_delay_s + plan.duration_s) + " s, over the " +
                     std::to_string(profile_.motion.max_playback_s) + " s playback cap");
  const auto& model = profile_.model;
  const double tick = 1.0 / profile_.motion.sampling.rate_hz;
  streams.assign(arms_.size(), {});
  for (size_t i = 0; i < arms_.size(); ++i) {
    const auto& p = plan.arms[i];
    if (p.arm != arms_[i].name)
      return fault("invalid_trajectory", "arm order differs: " + p.arm, p.arm);
    if (!p.moves) continue;
    if (p.times.size() != p.joints.size() || p.times.empty())
      return fault("invalid_trajectory", "times and joints differ in length", p.arm);
    for (size_t k = 0; k < p.joints.size(); ++k) {
      if (!std::isfinite(p.times[k]) || (k > 0 && !(p.times[k] > p.times[k - 1])))
        return fault("invalid_trajectory",
                     "time stamps must be finite and increasing (sample " + std::to_string(k) + ")",
                     p.arm);
      if (p.joints[k].size() != model.dof() || !p.joints[k].allFinite())
        return fault("invalid_trajectory",
                     "sample " + std::to_string(k) + " is not " + std::to_string(model.dof()) +
                         " finite joint values",
                     p.arm);
      if (auto why = limit_violation(model, p.joints, k, joints(arms_[i]),
                                     profile_.motion.seed_limit_tolerance_rad))
        return fault("invalid_trajectory", "sample " + std::to_string(k) + " " + *why, p.arm);
      // The profile's bound on the change between successive samples (Kino: 0.15 rad), checked
      // again here, whoever made the plan.
      const double bound = profile_.motion.max_joint_step_rad;
      if (bound > 0.0 && k > 0 &&
          (p.joints[k] - p.joints[k - 1]).cwiseAbs().maxCoeff() >= bound)
        return fault("invalid_trajectory",
                     "samples " + std::to_string(k - 1) + " and " + std::to_string(k) +
                         " differ by " +
                         std::to_string((p.joints[k] - p.joints[k - 1]).cwiseAbs().maxCoeff()) +
                         " rad, at or over the " + std::to_string(bound) + " rad step bound",
                     p.arm);
    }
    // The references exactly as they will be sent (ARX's interpolator checked at the same tick).
    streams[i] = reference_stream(p, tick, plan.duration_s + plan.final_hold_s);
    if (auto v = check_stream(streams[i], tick, profile_.motion.joint_limits, {}, p.times))
      return fault("invalid_trajectory", v->message(), p.arm);
  }
  return std::nullopt;
}

Expected<robot::ExecutionReport, robot::Fault> SimRobot::execute(const motion::Plan& plan) {
  std::vector<std::vector<Eigen::VectorXd>> streams;
  if (auto refused = check_plan(plan, streams)) return unexpected(*refused);
  // The monitor checks every control tick of this execution (start delay, motion, settling).
  struct Executing {
    SimRobot& r;
    explicit Executing(SimRobot& robot) : r(robot) {
      r.executing_ = true;
      r.safety_stop_.reset();
    }
    ~Executing() { r.executing_ = false; }
  } executing(*this);
  try {
    return run_plan(plan, streams);
  } catch (const SimulatorError& e) {
    return unexpected(fault(e.code(), e.what()));
  }
}

robot::ArmExecution SimRobot::arm_execution(size_t i, const motion::Plan& plan,
                                            double max_error) const {
  robot::ArmExecution e;
  const Arm& a = arms_[i];
  e.arm = a.name;
  e.moved = plan.arms[i].moves;
  e.measured_joints = joints(a);
  e.submitted_joints = a.target;
  e.requested_joints = e.moved ? plan.arms[i].joints.back() : a.target;
  e.requested_tcp = profile_.model.fk(e.requested_joints);
  e.measured_tcp = tcp_in_base(a);
  e.max_tracking_error_rad = max_error;
  return e;
}

robot::ExecutionReport SimRobot::safety_hold(const motion::Plan& plan,
                                             robot::ExecutionReport report,
                                             const std::vector<double>& max_error) {
  report.safety_stop = safety_stop_;
  executing_ = false;  // the hold is observed, not checked again
  stop();
  // The servos brake onto the measured joints, then the arms retreat back along the last
  // references sent (at most 0.3 s of the way they came) so that they end apart, and hold.
  const int per_tick = steps_per_tick();
  step(3 * per_tick);
  // A hand in the workspace: stop and hold; moving at all, even back, is what must not happen.
  const bool human = safety_stop_ && safety_stop_->reason == "human_in_workspace";
  const int back =
      human ? 0 : static_cast<int>(std::lround(0.3 * profile_.motion.sampling.rate_hz));
  for (int k = static_cast<int>(sent_.size()) - 1, n = 0; k >= 0 && n < back; --k, ++n) {
    for (size_t i = 0; i < arms_.size(); ++i) arms_[i].target = sent_[static_cast<size_t>(k)][i];
    step(per_tick);
  }
  step(10 * per_tick);
  stop();
  step(5 * per_tick);
  for (size_t i = 0; i < arms_.size(); ++i)
    report.arms.push_back(arm_execution(i, plan, max_error[i]));
  report.finished_s = data_->time;
  return report;
}

robot::Fault SimRobot::halt_on_interrupt() {
  stop();
  // The servos brake the arms onto the references; wait for rest, at most 0.5 s.
  const int per_tick = steps_per_tick();
  for (double waited = 0.0; waited < 0.5; waited += per_tick * timestep()) {
    step(per_tick);
    double speed = 0.0;
    for (const auto& a : arms_) speed = std::max(speed, velocities(a).cwiseAbs().maxCoeff());
    for (int d : body_.dof) speed = std::max(speed, std::abs(data_->qvel[d]));  // and the body
    if (speed < 0.01) break;
  }
  // Hold where they came to rest, not where the brake began (no creep back afterwards).
  stop();
  step(5 * per_tick);
  return fault("interrupted", "the operator interrupted the motion; the arms hold where they are");
}

Expected<robot::ExecutionReport, robot::Fault> SimRobot::run_plan(
    const motion::Plan& plan, const std::vector<std::vector<Eigen::VectorXd>>& streams) {
  robot::ExecutionReport report;
  report.started_s = data_->time;
  const double dt = timestep();
  const auto& ms = profile_.motion;
  const bool streaming = ms.submission != "timestamped_trajectory";
  const double tick = 1.0 / ms.sampling.rate_hz;
  const int per_tick = steps_per_tick();
  // Start delay, a control tick at a time, so that an interrupt is seen.
  const int delay_steps = static_cast<int>(std::lround(plan.start_delay_s / dt));
  std::vector<double> max_error(arms_.size(), 0.0);
  sent_.clear();
  for (int k = 0; k < delay_steps; ++k) {
    if (k % per_tick == 0 && interrupt::requested()) return unexpected(halt_on_interrupt());
    step(1);
    if (safety_stop_) return safety_hold(plan, std::move(report), max_error);
  }
  const int n = static_cast<int>(std::ceil((plan.duration_s + plan.final_hold_s) / dt - 1e-9));
  // Arrival is judged on the reads of the final hold itself for final_hold (Kino); the other
  // rules read after the reference ends.
  std::vector<std::unique_ptr<motion::SettleDetector>> settle;
  for (size_t i = 0; i < arms_.size(); ++i)
    settle.push_back(plan.arms[i].moves ? std::make_unique<motion::SettleDetector>(
                                              profile_.settling, plan.arms[i].joints.back())
                                        : nullptr);
  const bool in_hold_rule = profile_.settling.method == motion::SettleMethod::final_hold;
  for (int k = 1; k <= n; ++k) {
    if ((k - 1) % per_tick == 0 && interrupt::requested()) return unexpected(halt_on_interrupt());
    const double t = k * dt;
    for (size_t i = 0; i < arms_.size(); ++i) {
      if (!plan.arms[i].moves) continue;
      // YAM streams references at the trajectory rate; ARX's SDK interpolates timestamps.
      if (streaming) {
        const auto tick_index = static_cast<size_t>(std::floor(t / tick + 1e-9));
        arms_[i].target = streams[i][std::min(tick_index, streams[i].size() - 1)];
      } else {
        arms_[i].target = motion::joints_at(plan.arms[i], t);
      }
    }
    apply_references();
    if ((k - 1) % per_tick == 0) {
      sent_.emplace_back();
      for (const auto& a : arms_) sent_.back().push_back(a.target);
    }
    physics_step();
    if (safety_stop_) return safety_hold(plan, std::move(report), max_error);
    if (in_hold_rule && k % per_tick == 0 && t > plan.duration_s + 1e-9)
      for (size_t i = 0; i < arms_.size(); ++i)
        if (settle[i]) settle[i]->add(data_->time, joints(arms_[i]), velocities(arms_[i]));
    for (size_t i = 0; i < arms_.size(); ++i) {
      if (!plan.arms[i].moves) continue;
      const double err = (arms_[i].target - joints(arms_[i])).cwiseAbs().maxCoeff();
      max_error[i] = std::max(max_error[i], err);
      if (profile_.tracking_guard_rad && err > *profile_.tracking_guard_rad) {
        stop();
        return unexpected(fault("tracking_fault",
                                "tracking error " + std::to_string(err) + " rad exceeds the " +
                                    std::to_string(*profile_.tracking_guard_rad) + " rad guard",
                                arms_[i].name));
      }
    }
  }
  // Settling over measured samples at the trajectory rate, per the profile's rules, within
  // the playback cap (Kino: 30 s from the start of the command).
  const double cap = ms.max_playback_s;
  bool pending = true;
  while (pending) {
    pending = false;
    const bool last = cap > 0.0 && data_->time - report.started_s + tick > cap;
    for (size_t i = 0; i < arms_.size(); ++i)
      if (settle[i] && !settle[i]->decided())
        pending |= !settle[i]->add(last ? data_->time + 1e9 : data_->time, joints(arms_[i]),
                                   velocities(arms_[i]));
    if (pending && interrupt::requested()) return unexpected(halt_on_interrupt());
    if (pending) step(per_tick);
    if (safety_stop_) return safety_hold(plan, std::move(report), max_error);
  }
  for (size_t i = 0; i < arms_.size(); ++i) {
    robot::ArmExecution e = arm_execution(i, plan, max_error[i]);
    if (settle[i]) e.settle = settle[i]->report();
    report.arms.push_back(std::move(e));
  }
  report.finished_s = data_->time;
  return report;
}

Expected<robot::BodyExecution, robot::Fault> SimRobot::move_body(
    const std::vector<Eigen::VectorXd>& refs, double rate_hz) {
  if (!profile_.body) return unexpected(fault("invalid_command", "this robot has no mobile body"));
  const auto& joints = profile_.body->joints;
  const auto n = static_cast<Eigen::Index>(joints.size());
  if (refs.empty() || !std::isfinite(rate_hz) || rate_hz <= 0.0 || rate_hz > 1000.0)
    return unexpected(fault("invalid_trajectory", "a body motion needs references at a rate"));
  // Defence in depth, as for arm plans: ranges, speeds and the start are checked again here.
  const Eigen::VectorXd now = body_joints();
  for (size_t k = 0; k < refs.size(); ++k) {
    const auto& r = refs[k];
    if (r.size() != n || !r.allFinite())
      return unexpected(fault("invalid_trajectory", "body reference " + std::to_string(k) +
                                                        " is not one finite value per joint"));
    for (Eigen::Index j = 0; j < n; ++j) {
      const auto& bj = joints[static_cast<size_t>(j)];
      if (!bj.continuous && (r[j] < bj.lower - 1e-9 || r[j] > bj.upper + 1e-9))
        return unexpected(fault("invalid_trajectory", "body reference " + std::to_string(k) +
                                                          " puts " + bj.name + " outside its range"));
      const Eigen::VectorXd& before = k == 0 ? now : refs[k - 1];
      const double tol = k == 0 ? 0.05 : bj.speed / rate_hz * (1.0 + 1e-6) + 1e-9;
      if (std::abs(r[j] - before[j]) > tol)
        return unexpected(fault("invalid_trajectory",
                                k == 0 ? "the body motion does not start where the body is (" +
                                             bj.name + ")"
                                       : "the body motion moves " + bj.name +
                                             " faster than its speed limit"));
    }
  }
  try {
    return run_body(refs, rate_hz);
  } catch (const SimulatorError& e) {
    return unexpected(fault(e.code(), e.what()));
  }
}

Expected<robot::BodyExecution, robot::Fault> SimRobot::run_body(
    const std::vector<Eigen::VectorXd>& refs, double rate_hz) {
  robot::BodyExecution e;
  for (const auto& j : profile_.body->joints) e.joints.push_back(j.name);
  e.started_s = data_->time;
  e.requested = refs.back();
  const int per_tick = std::max(1, static_cast<int>(std::lround(1.0 / rate_hz / timestep())));
  const auto track = [&] {
    e.max_tracking_error =
        std::max(e.max_tracking_error, (body_.target - body_joints()).cwiseAbs().maxCoeff());
  };
  for (const auto& r : refs) {
    if (interrupt::requested()) return unexpected(halt_on_interrupt());
    body_.target = r;
    step(per_tick);
    track();
  }
  // Settle: every joint within 1 cm or 0.01 rad of the target and nearly still, 1 s at most.
  for (double waited = 0.0; waited < 1.0; waited += per_tick * timestep()) {
    const auto m = measure_body();
    if ((m->position - e.requested).cwiseAbs().maxCoeff() < 0.01 &&
        m->velocity.cwiseAbs().maxCoeff() < 0.02) {
      e.settled = true;
      break;
    }
    if (interrupt::requested()) return unexpected(halt_on_interrupt());
    step(per_tick);
  }
  e.measured = body_joints();
  e.finished_s = data_->time;
  return e;
}

Expected<robot::GripperReport, robot::Fault> SimRobot::set_gripper(
    const std::vector<std::optional<double>>& openings) {
  if (openings.size() != arms_.size())
    return unexpected(fault("invalid_command", "one opening (or null) per arm is needed"));
  for (const auto& o : openings)
    if (o && !(std::isfinite(*o) && *o >= 0.0 && *o <= 1.0))
      return unexpected(fault("invalid_command", "gripper openings must be within [0, 1]"));
  try {
    return run_gripper(openings);
  } catch (const SimulatorError& e) {
    return unexpected(fault(e.code(), e.what()));
  }
}

Expected<robot::GripperReport, robot::Fault> SimRobot::run_gripper(
    const std::vector<std::optional<double>>& openings) {
  const double travel = profile_.gripper_travel_m;
  for (size_t i = 0; i < arms_.size(); ++i) {
    if (!openings[i]) continue;
    arms_[i].gripper_command = arms_[i].gripper_reference = *openings[i];
    arms_[i].gripper_contact = false;
  }
  // Run until the fingers stop (at least 0.15 s, at most 1.5 s).
  const double dt = timestep();
  double still = 0.0, elapsed = 0.0;
  while (elapsed < 1.5) {
    if (interrupt::requested()) return unexpected(halt_on_interrupt());
    step(5);
    elapsed += 5 * dt;
    double speed = 0.0;
    for (const auto& a : arms_) speed = std::max(speed, std::abs(data_->qvel[a.finger_dof]));
    still = speed < 2e-3 ? still + 5 * dt : 0.0;
    if (elapsed >= 0.15 && still >= 0.05) break;
  }
  robot::GripperReport report;
  for (size_t i = 0; i < arms_.size(); ++i) {
    Arm& a = arms_[i];
    robot::GripperExecution g;
    g.arm = a.name;
    g.requested = openings[i];
    const double measured = finger(a) / travel;
    if (openings[i] && std::abs(measured - *openings[i]) * travel > 0.002) {
      // Blocked by an object: bring the reference near the measured opening, keeping a squeeze.
      a.gripper_contact = true;
      const double margin = profile_.gripper_contact_margin_m / travel;
      a.gripper_reference = *openings[i] < measured ? std::max(0.0, measured - margin)
                                                    : std::min(1.0, measured + margin);
    }
    g.submitted = a.gripper_reference;
    g.measured = std::clamp(measured, 0.0, 1.0);
    g.residual = (openings[i] ? *openings[i] : a.gripper_command) - g.measured;
    g.torque = data_->actuator_force[a.gripper_actuator];
    g.contact = a.gripper_contact;
    report.arms.push_back(g);
  }
  step(25);  // settle on the new reference
  return report;
}

}  // namespace gptpolicy::sim
