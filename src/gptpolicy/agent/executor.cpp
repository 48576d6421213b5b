#include "gptpolicy/agent/executor.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "gptpolicy/motion/body_plan.hpp"
#include "gptpolicy/motion/profile.hpp"
#include "gptpolicy/perception/triangulation.hpp"
#include "gptpolicy/safety/base_check.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

std::string camera_label(const std::string& tool_camera) {
  // The tool names cameras left / right / top (wrist / top for one arm).
  if (tool_camera == "left" || tool_camera == "right") return tool_camera + "_wrist";
  if (tool_camera == "wrist") return "right_wrist";
  return tool_camera;
}

// Runs a robot command and times it; a fault is put into out. Returns the command's result.
template <class Command>
auto run_on_robot(Execution& out, Command&& command) {
  const auto t0 = std::chrono::steady_clock::now();
  auto report = command();
  out.dispatch_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  out.result.status = protocol::ResultStatus::executed;
  if (!report) {
    out.fault = report.error();
    out.result.execution_feedback = {{"fault", report.error().to_json()}};
  }
  return report;
}

}  // namespace

Executor::Executor(robot::Robot& robot, EpisodeSafety* safety)
    : robot_(robot), planner_(robot.profile().model, robot.profile().motion), safety_(safety) {
  if (!safety_) {
    owned_safety_ = std::make_unique<EpisodeSafety>(robot.profile());
    safety_ = owned_safety_.get();
  }
}

void Executor::remember_cameras(int step, const std::vector<robot::CameraFrame>& frames) {
  for (const auto& f : frames) cameras_[step][f.camera] = f.model;
  // Depth is read at the current observation only: a full image per camera and step is too much
  // to keep, and a feature seen earlier is triangulated instead.
  depth_.clear();
  depth_step_ = step;
  for (const auto& f : frames)
    if (f.depth) depth_[f.camera] = *f.depth;
}

json plan_summary(const motion::Plan& plan, const robot::RobotProfile& profile) {
  json arms = json::object();
  for (const auto& a : plan.arms) {
    if (!a.moves) continue;
    json tcp = json::array();
    for (const auto& p : a.planned_tcp)
      tcp.push_back({p.position.x(), p.position.y(), p.position.z()});
    arms[a.arm] = {{"planned_tcp_points", tcp},
                   {"segment_endpoint_error_m", a.segment_error_m},
                   {"segment_endpoint_error_rad", a.segment_error_rad},
                   {"samples", a.ik_samples}};
  }
  return {{"planned_duration_s", plan.duration_s},
          {"segment_durations_s", plan.segment_durations_s},
          {"start_delay_s", plan.start_delay_s},
          {"final_hold_s", plan.final_hold_s},
          {"ik_tolerances",
           {{"m", profile.motion.ik.execution_tolerance_m},
            {"rad", profile.motion.ik.execution_tolerance_rad}}},
          {"arms", arms}};
}

std::optional<safety::SafetyVerdict> Executor::check(const motion::Plan& plan,
                                                     const std::vector<Eigen::VectorXd>& q) {
  if (!safety_->plan_checks()) return std::nullopt;
  sync_mounts();
  safety::SafetyVerdict v = safety::check_plan(safety_->model(), plan, q, check_scratch_);
  safety_->count_plan(v);
  if (!v.accepted && v.rejection) safety_->count_rejection(v.rejection->reason);
  return v;
}

namespace {

// The rejection's fields for the model, as the tool result's details.
json safety_details(const std::string& tool, const safety::SafetyRejection& r) {
  return {{"requested_motion", tool},
          {"safety_reason", std::string(to_string(r.reason))},
          {"arm", r.arm},
          {"body_a", r.body_a},
          {"body_b", r.body_b},
          {"time_s", r.time_s},
          {"sample", r.sample},
          {"distance_m", r.distance_m},
          {"limit", r.limit},
          {"message", r.message}};
}

// Joints of each arm more than tolerance outside their limits, by arm slot.
std::vector<std::vector<int>> far_outside(const kinematics::ArmModel& model,
                                          const std::vector<Eigen::VectorXd>& q, double tolerance) {
  std::vector<std::vector<int>> out(q.size());
  const auto& l = model.limits();
  for (size_t a = 0; a < q.size(); ++a)
    for (Eigen::Index j = 0; j < q[a].size() && j < l.lower.size(); ++j)
      if (q[a][j] < l.lower[j] - tolerance || q[a][j] > l.upper[j] + tolerance)
        out[a].push_back(static_cast<int>(j));
  return out;
}

bool any(const std::vector<std::vector<int>>& v) {
  for (const auto& x : v)
    if (!x.empty()) return true;
  return false;
}

}  // namespace

Execution Executor::motion(const std::vector<motion::Waypoint>& waypoints, const std::string& tool,
                           bool dispatch) {
  Execution out;
  out.result.tool = tool;
  const auto state = robot_.measure();
  std::vector<Eigen::VectorXd> q;
  for (const auto& s : state) q.push_back(s.joint_pos);
  const auto& profile = robot_.profile();
  const auto outside =
      far_outside(profile.model, q, profile.motion.seed_limit_tolerance_rad + 1e-9);
  if (any(outside)) {
    if (dispatch) return recover(tool, state);
    json joints = json::object();
    for (size_t a = 0; a < state.size(); ++a)
      if (!outside[a].empty()) joints[state[a].arm] = outside[a];
    out.result.status = protocol::ResultStatus::answered;
    out.result.result = {
        {"accepted", false},
        {"executed", false},
        {"reason", "ik_seed_out_of_limits"},
        {"joints_outside_limits", joints},
        {"message",
         "joints are outside their limits (pushed by a contact); the next move_to or "
         "move_eef_chunk first moves them back inside, then that request may be sent again"}};
    return out;
  }
  const motion::Plan plan = planner_.plan(waypoints, q, robot_.arm_names(), scratch_);
  if (!plan.accepted) {
    const auto& r = *plan.rejection;
    json details = {{"requested_motion", tool},
                    {"arm", r.arm},
                    {"segment", r.segment},
                    {"sample", r.sample},
                    {"ik_reason", motion::to_string(r.reason)},
                    {"translation_residual_m", r.residual_m},
                    {"rotation_residual_rad", r.residual_rad},
                    {"best_residual_m", r.residual_m},
                    {"best_residual_rad", r.residual_rad}};
    if (!dispatch) {
      out.result.status = protocol::ResultStatus::answered;
      out.result.result = {{"accepted", false},
                           {"executed", false},
                           {"reason", motion::to_string(r.reason)},
                           {"message", r.message},
                           {"failure", details}};
      return out;
    }
    out.result = protocol::rejected(
        tool,
        {protocol::Reason::motion_not_executed,
         r.message + " (" + std::string(motion::to_string(r.reason)) + "); nothing was sent", ""});
    out.result.result = details;
    return out;
  }
  const json summary = plan_summary(plan, profile);
  const auto verdict = check(plan, q);
  const json safety_json = verdict ? verdict->to_json() : json{{"collision_checked", false}};
  if (verdict && !verdict->accepted && verdict->rejection) {
    const auto& r = *verdict->rejection;
    const std::string reason(safety::to_string(r.reason));
    json details = safety_details(tool, r);
    if (!dispatch) {
      out.result.status = protocol::ResultStatus::answered;
      out.result.result = {
          {"accepted", false},     {"executed", false},  {"reason", reason},
          {"message", r.message},  {"failure", details}, {"collision_checked", true},
          {"safety", safety_json}, {"plan", summary},    {"would_be_refused", true}};
      return out;
    }
    out.result = protocol::rejected(
        tool, {protocol::Reason::motion_not_executed,
               "safety check (" + reason + "): " + r.message + "; nothing was sent", ""});
    details["safety"] = safety_json;
    out.result.result = details;
    return out;
  }
  if (!dispatch) {
    out.result.status = protocol::ResultStatus::answered;
    out.result.result = {{"accepted", true},      {"executed", false},
                         {"plan", summary},       {"collision_checked", verdict.has_value()},
                         {"safety", safety_json}, {"would_be_refused", false}};
    return out;
  }
  auto report = run_on_robot(out, [&] { return robot_.execute(plan); });
  out.result.result = {
      {"plan", summary}, {"executed", report.has_value()}, {"safety", safety_json}};
  if (!report) return out;
  json fb = json::object();
  for (const auto& a : report->arms)
    if (a.moved) fb[a.arm] = a.to_json();
  if (report->safety_stop) {
    // The monitor stopped the motion short of its end; the model must know.
    fb["safety_stop"] = report->safety_stop->to_json();
    fb["safety_stop"]["message"] =
        "the safety monitor stopped this motion (" + report->safety_stop->reason +
        "); the arms hold where they stopped and the rest of the request was not executed" +
        (report->safety_stop->reason == "human_in_workspace"
             ? ". A person's hand entered the workspace: wait until it has left"
             : "");
    out.result.result["completed"] = false;
  }
  out.result.execution_feedback = fb;
  out.result.trace = {{"started_s", report->started_s}, {"finished_s", report->finished_s}};
  return out;
}

Execution Executor::recover(const std::string& tool,
                            const std::vector<robot::ArmMeasurement>& state) {
  Execution out;
  out.result.tool = tool;
  const auto& profile = robot_.profile();
  const auto& l = profile.model.limits();
  // Inside the safety layer's joint-limit margin too, so that the move back is not refused.
  const double margin = std::max(kRecoveryMarginRad, profile.safety.joint_limit_margin_rad + 0.01);
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> from, to;
  json joints = json::object(), from_j = json::object(), to_j = json::object();
  for (const auto& st : state) {
    names.push_back(st.arm);
    from.push_back(st.joint_pos);
    Eigen::VectorXd target = st.joint_pos;
    json moved = json::array(), f = json::array(), t = json::array();
    for (Eigen::Index j = 0; j < target.size() && j < l.lower.size(); ++j) {
      if (target[j] >= l.lower[j] && target[j] <= l.upper[j]) continue;
      const double lo = l.lower[j] + margin, hi = l.upper[j] - margin;
      target[j] = lo <= hi ? std::clamp(target[j], lo, hi) : 0.5 * (l.lower[j] + l.upper[j]);
      moved.push_back(j + 1);
      f.push_back(st.joint_pos[j]);
      t.push_back(target[j]);
    }
    if (!moved.empty()) {
      joints[st.arm] = moved;
      from_j[st.arm] = f;
      to_j[st.arm] = t;
    }
    to.push_back(std::move(target));
  }
  const motion::Plan plan = joint_space_plan(profile, names, from, to);
  json recovery = {{"reason", "joints_outside_limits"},
                   {"joints", joints},
                   {"from_rad", from_j},
                   {"to_rad", to_j},
                   {"executed", false}};
  const std::string again = "; the " + tool + " request itself was not executed";
  const auto verdict = check(plan, from);
  recovery["safety"] = verdict ? verdict->to_json() : json{{"collision_checked", false}};
  if (verdict && !verdict->accepted && verdict->rejection) {
    const auto& r = *verdict->rejection;
    out.result = protocol::rejected(
        tool, {protocol::Reason::motion_not_executed,
               "joints are outside their limits and the move back inside was refused by the "
               "safety check (" +
                   std::string(safety::to_string(r.reason)) + ": " + r.message + ")" + again +
                   "; nothing was sent",
               ""});
    recovery["failure"] = safety_details("recovery", r);
    out.result.result = {{"recovery", recovery}};
    return out;
  }
  auto report = run_on_robot(out, [&] { return robot_.execute(plan); });
  safety_->count_recovery();
  recovery["executed"] = report.has_value();
  out.result.result = {{"request_executed", false}, {"recovery", recovery}};
  if (!report) return out;
  json fb = json::object();
  for (const auto& a : report->arms)
    if (a.moved) fb[a.arm] = a.to_json();
  if (report->safety_stop) fb["safety_stop"] = report->safety_stop->to_json();
  out.result.execution_feedback = fb;
  out.result.result["message"] =
      "a contact had pushed joints outside their limits: they were moved back inside "
      "(recovery)" +
      again + " and may be sent again";
  out.result.trace = {{"started_s", report->started_s}, {"finished_s", report->finished_s}};
  return out;
}

Execution Executor::gripper(const protocol::SetGripper& g) {
  Execution out;
  out.result.tool = "set_gripper";
  auto report = run_on_robot(out, [&] { return robot_.set_gripper(g.openings); });
  if (report) {
    out.result.execution_feedback = report->to_json();
    return out;
  }
  // A command the robot refused moved nothing: the model gets the reason and may try again.
  if (report.error().code == "invalid_command") {
    const robot::Fault refused = *out.fault;
    out.fault.reset();
    out.result = protocol::rejected(
        "set_gripper", {protocol::Reason::motion_not_executed,
                        "the robot refused the gripper command (" + refused.code + ": " +
                            refused.message + "); nothing was sent",
                        "arguments.openings"});
    out.result.execution_feedback = {{"fault", refused.to_json()}};
  }
  return out;
}

Execution Executor::locate(const protocol::LocatePoint& l, int step) {
  Execution out;
  auto refuse = [&](protocol::Reason reason, std::string message, std::string field) {
    out.result = protocol::rejected("locate_point", {reason, std::move(message), std::move(field)});
    return out;
  };
  // Every argument is checked against the recorded observations before anything is computed.
  const auto find = [&](int at, const std::string& camera) -> const perception::CameraModel* {
    const auto s = cameras_.find(at);
    if (s == cameras_.end()) return nullptr;
    const auto c = s->second.find(camera_label(camera));
    return c == s->second.end() ? nullptr : &c->second;
  };
  const auto outside = [](const perception::CameraModel& m, const std::string& what) {
    return what + " must lie inside the " + std::to_string(m.width) + "x" +
           std::to_string(m.height) + " image (origin at the top-left corner)";
  };
  const perception::CameraModel* view = find(step, l.camera);
  if (!view)
    return refuse(protocol::Reason::no_such_observation,
                  "no image from camera " + l.camera + " at step " + std::to_string(step),
                  "arguments.camera");
  if (!view->contains(l.pixel_xy))
    return refuse(protocol::Reason::out_of_range, outside(*view, "pixel_xy"), "arguments.pixel_xy");
  const perception::CameraModel* ref = nullptr;
  const int ref_step = l.reference_step.value_or(step);
  const std::string ref_camera = l.reference_camera.value_or(l.camera);
  if (l.reference_pixel_xy) {
    if (ref_step > step)
      return refuse(protocol::Reason::out_of_range,
                    "reference_step " + std::to_string(ref_step) + " is after this step (" +
                        std::to_string(step) + ")",
                    "arguments.reference_step");
    if (ref_step == step && camera_label(ref_camera) == camera_label(l.camera))
      return refuse(protocol::Reason::conflicting_fields,
                    "the reference is this same observation: give an earlier reference_step, "
                    "another reference_camera, or both",
                    l.reference_camera ? "arguments.reference_camera" : "arguments.reference_step");
    if (!cameras_.count(ref_step))
      return refuse(protocol::Reason::no_such_observation,
                    "no observation was recorded at step " + std::to_string(ref_step),
                    "arguments.reference_step");
    ref = find(ref_step, ref_camera);
    if (!ref)
      return refuse(protocol::Reason::no_such_observation,
                    "no image from camera " + ref_camera + " at step " + std::to_string(ref_step),
                    l.reference_camera ? "arguments.reference_camera" : "arguments.reference_step");
    if (!ref->contains(*l.reference_pixel_xy))
      return refuse(protocol::Reason::out_of_range, outside(*ref, "reference_pixel_xy"),
                    "arguments.reference_pixel_xy");
  }
  const auto ray = view->ray(l.pixel_xy);
  const auto ref_ray = ref ? ref->ray(*l.reference_pixel_xy) : std::nullopt;
  if (!ray || (ref && !ref_ray))
    return refuse(protocol::Reason::out_of_range,
                  "the pixel lies where the camera's lens model cannot be inverted",
                  ray ? "arguments.reference_pixel_xy" : "arguments.pixel_xy");

  out.result.tool = "locate_point";
  out.result.status = protocol::ResultStatus::answered;
  // Everything is reported in each arm's base frame (the frame targets are given in).
  // Each arm's base frame now (a mobile body moves them; earlier views were put in the world).
  const auto& arms = robot_.profile().arms;
  const auto mounts = robot_.arm_mounts();
  const auto per_arm = [&](const Eigen::Vector3d& world) {
    json pts = json::object();
    for (size_t i = 0; i < arms.size(); ++i) {
      const Eigen::Vector3d p = mounts[i].inverse().transform(world);
      pts[arms[i].name] = {p.x(), p.y(), p.z()};
    }
    return pts;
  };
  json rays = json::object();
  for (size_t i = 0; i < arms.size(); ++i) {
    const auto inv = mounts[i].inverse();
    const Eigen::Vector3d o = inv.transform(ray->origin), d = inv.orientation * ray->direction;
    rays[arms[i].name] = {{"origin", {o.x(), o.y(), o.z()}},
                          {"direction", {d.x(), d.y(), d.z()}}};
  }
  json answer = {{"camera", l.camera},
                 {"pixel_xy", {l.pixel_xy.x(), l.pixel_xy.y()}},
                 {"ray", rays},
                 {"metric_position_available", false}};
  bool metric = false;
  if (ref) {
    const perception::Ray pair[] = {*ref_ray, *ray};
    const auto tri = perception::triangulate(pair);
    json t = tri.diagnostics_json();
    t["reference"] = {{"step", ref_step},
                      {"camera", ref_camera},
                      {"pixel_xy", {l.reference_pixel_xy->x(), l.reference_pixel_xy->y()}}};
    if (tri.point) {
      t["position"] = per_arm(*tri.point);
      json px = json::array();
      const std::pair<const perception::CameraModel*, Eigen::Vector2d> views[] = {
          {ref, *l.reference_pixel_xy}, {view, l.pixel_xy}};
      for (const auto& [m, seen] : views) {
        const auto back = m->project(*tri.point);
        px.push_back(back ? json((*back - seen).norm()) : json(nullptr));
      }
      t["reprojection_px"] = px;
    }
    t["use"] = tri.valid() ? "metric: may be used as a motion target"
                           : "diagnostic only, not a motion target: " +
                                 std::string(perception::advice(tri.status));
    metric = tri.valid();
    answer["triangulation"] = t;
  }
  // The simulator's depth buffer, when this run asked for it (real RGB robots have none).
  if (const auto d = depth_.find(camera_label(l.camera));
      depth_step_ == step && d != depth_.end()) {
    json reading = {{"source", "simulator_depth"}};
    const auto z = d->second.at(l.pixel_xy);
    const Eigen::Vector3d axis = view->world_from_camera.orientation * Eigen::Vector3d::UnitZ();
    const double cos_axis = ray->direction.dot(axis);
    if (z && cos_axis > 1e-6) {
      const double range = *z / cos_axis;  // z is along the optical axis, range along the ray
      reading["valid"] = true;
      reading["depth_m"] = *z;
      reading["range_m"] = range;
      reading["position"] = per_arm(ray->origin + range * ray->direction);
      metric = true;
    } else {
      reading["valid"] = false;
      reading["reason"] = "no surface within the depth range at this pixel";
    }
    answer["depth"] = reading;
  }
  answer["metric_position_available"] = metric;
  out.result.result = answer;
  return out;
}

Execution Executor::execute(const protocol::ToolCall& call, int step) {
  // A person's hand in the shared workspace: nothing that moves is planned or sent.
  const bool moves = std::holds_alternative<protocol::MoveTo>(call.request) ||
                     std::holds_alternative<protocol::MoveEefChunk>(call.request) ||
                     std::holds_alternative<protocol::SetGripper>(call.request) ||
                     std::holds_alternative<protocol::MoveBody>(call.request);
  if (moves && robot_.human_in_workspace()) {
    safety_->count_human_refusal();
    Execution out;
    out.result = protocol::rejected(
        call.name, {protocol::Reason::human_in_workspace,
                    "a person's hand is in the shared workspace; nothing moved. Wait until the "
                    "hand has left, then send the request again",
                    ""});
    return out;
  }
  if (robot_.profile().one_arm_per_call) {
    // Morphi Kino: one arm per call (paper's table); a request for both is refused whole.
    std::vector<bool> named(robot_.arm_names().size(), false);
    const auto mark = [&](const protocol::ArmTargets& t) {
      for (size_t a = 0; a < t.size() && a < named.size(); ++a)
        if (t[a]) named[a] = true;
    };
    if (const auto* m = std::get_if<protocol::MoveTo>(&call.request)) mark(m->target);
    if (const auto* c = std::get_if<protocol::MoveEefChunk>(&call.request))
      for (const auto& w : c->poses) mark(w);
    if (const auto* p = std::get_if<protocol::CheckPath>(&call.request))
      for (const auto& w : p->poses) mark(w);
    if (const auto* g = std::get_if<protocol::SetGripper>(&call.request))
      for (size_t a = 0; a < g->openings.size() && a < named.size(); ++a)
        named[a] = named[a] || g->openings[a].has_value();
    if (std::count(named.begin(), named.end(), true) > 1) {
      Execution out;
      out.result = protocol::rejected(
          call.name, {protocol::Reason::one_arm_per_call,
                      "this robot moves one arm per call: give null for the other arm and send "
                      "its motion as a separate call; nothing moved",
                      "arguments"});
      return out;
    }
  }
  if (const auto* b = std::get_if<protocol::MoveBody>(&call.request))
    return body_motion(*b, call.name);
  if (const auto* w = std::get_if<protocol::Wait>(&call.request)) {
    Execution out;
    out.result.tool = call.name;
    out.result.status = protocol::ResultStatus::answered;
    const double start = robot_.now();
    const auto wall = std::chrono::steady_clock::now();
    robot_.hold(w->seconds);
    out.dispatch_wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
    out.result.result = {{"waited_s", robot_.now() - start},
                         {"message", "the arms held their targets; a fresh observation follows"}};
    return out;
  }
  if (const auto* m = std::get_if<protocol::MoveTo>(&call.request))
    return motion({m->target}, call.name, true);
  if (const auto* c = std::get_if<protocol::MoveEefChunk>(&call.request))
    return motion(c->poses, call.name, true);
  if (const auto* p = std::get_if<protocol::CheckPath>(&call.request))
    return motion(p->poses, call.name, false);
  if (const auto* g = std::get_if<protocol::SetGripper>(&call.request)) return gripper(*g);
  if (const auto* l = std::get_if<protocol::LocatePoint>(&call.request)) return locate(*l, step);
  Execution out;
  out.result.tool = call.name;
  out.result.status = protocol::ResultStatus::answered;
  out.ends_episode = true;
  out.result.result = {{"accepted", true},
                       {"note", "the request to end was recorded; it is not a success label"}};
  return out;
}

motion::Plan joint_space_plan(const robot::RobotProfile& profile,
                              const std::vector<std::string>& arms,
                              const std::vector<Eigen::VectorXd>& start,
                              const std::vector<Eigen::VectorXd>& target) {
  const auto& lim = profile.motion.joint_limits;
  // One progress profile s(t) in [0, 1] along the joint-space line of every arm, with scalar
  // limits that keep each joint within its own: |dq_i| * s' <= V_i, and so on.
  double sv = INFINITY, sa = INFINITY, sj = INFINITY;
  for (size_t a = 0; a < start.size(); ++a) {
    const Eigen::VectorXd dq = target[a] - start[a];
    for (Eigen::Index i = 0; i < dq.size(); ++i) {
      const double d = std::abs(dq[i]);
      if (d < 1e-9) continue;
      sv = std::min(sv, lim.velocity[i] / d);
      sa = std::min(sa, lim.acceleration[i] / d);
      sj = std::min(sj, lim.jerk[i] / d);
    }
  }
  motion::Plan plan;
  plan.accepted = true;
  plan.start_delay_s = profile.motion.start_delay_s;
  plan.final_hold_s = profile.motion.final_hold_s;
  // No acceleration or jerk limit (Kino): the progress profile's own rise and jerk times.
  if (!std::isfinite(sa)) sa = sv / profile.motion.progress_rise_time_s;
  if (!std::isfinite(sj)) sj = sa / profile.motion.progress_jerk_time_s;
  std::optional<motion::ProgressProfile> prof;
  if (std::isfinite(sv))
    if (auto p = motion::ProgressProfile::rest_to_rest(1.0, {sv, sa, sj})) prof = *p;
  if (prof) plan.duration_s = prof->duration();
  const double rate = profile.motion.sampling.rate_hz;
  const int n = std::max(1, static_cast<int>(std::ceil(plan.duration_s * rate)));
  for (size_t a = 0; a < start.size(); ++a) {
    motion::ArmPlan p;
    p.arm = arms[a];
    const Eigen::VectorXd dq = target[a] - start[a];
    p.moves = prof && dq.cwiseAbs().maxCoeff() >= 1e-9;
    if (p.moves) {
      for (int k = 0; k <= n; ++k) {
        const double t = plan.duration_s * k / n;
        p.times.push_back(t);
        p.joints.push_back(start[a] + prof->at(t).position * dq);
      }
    }
    plan.arms.push_back(std::move(p));
  }
  return plan;
}

void Executor::sync_mounts() {
  if (robot_.profile().body) safety_->update_mounts(robot_.arm_mounts());
}

Execution Executor::body_motion(const protocol::MoveBody& b, const std::string& tool) {
  Execution out;
  out.result.tool = tool;
  const auto refuse = [&](protocol::Reason reason, std::string message, std::string field) {
    out.result = protocol::rejected(tool, {reason, std::move(message), std::move(field)});
    return out;
  };
  const auto& profile = robot_.profile();
  const auto measured = robot_.measure_body();
  if (!profile.body || !measured)
    return refuse(protocol::Reason::unknown_tool, "this robot has no mobile body", "name");
  const auto& body = *profile.body;
  Eigen::VectorXd target = measured->position;
  const auto joint = [&](const char* name) { return body.index(name); };
  const auto set = [&](const char* name, double value) -> bool {
    const int i = joint(name);
    if (i < 0) return false;
    const auto& bj = body.joints[static_cast<size_t>(i)];
    if (!bj.continuous && (value < bj.lower || value > bj.upper)) return false;
    target[i] = value;
    return true;
  };
  const auto range = [&](const char* name) {
    const int i = joint(name);
    if (i < 0) return std::string(name) + " does not exist on this robot";
    const auto& bj = body.joints[static_cast<size_t>(i)];
    return std::string(name) + " must lie within [" + std::to_string(bj.lower) + ", " +
           std::to_string(bj.upper) + "] rad";
  };
  using Part = protocol::MoveBody::Part;
  if (b.part == Part::base) {
    const double d = std::hypot(b.forward_m, b.left_m);
    if (d > body.max_base_translation_m)
      return refuse(protocol::Reason::out_of_range,
                    "the base moves at most " + std::to_string(body.max_base_translation_m) +
                        " m per call (asked " + std::to_string(d) + " m); split the move",
                    "arguments.forward_m");
    if (std::abs(b.turn_rad) > body.max_base_rotation_rad)
      return refuse(protocol::Reason::out_of_range,
                    "the base turns at most " + std::to_string(body.max_base_rotation_rad) +
                        " rad per call; split the turn",
                    "arguments.turn_rad");
    const int ix = joint("base_x"), iy = joint("base_y"), iyaw = joint("base_yaw");
    const double yaw = measured->position[iyaw];
    const double x = target[ix] + std::cos(yaw) * b.forward_m - std::sin(yaw) * b.left_m;
    const double y = target[iy] + std::sin(yaw) * b.forward_m + std::cos(yaw) * b.left_m;
    if (!set("base_x", x) || !set("base_y", y))
      return refuse(protocol::Reason::out_of_range, "the base would leave its travel range",
                    "arguments.forward_m");
    target[iyaw] = yaw + b.turn_rad;
  } else if (b.part == Part::head) {
    if (!set("head_pan", b.pan_rad))
      return refuse(protocol::Reason::out_of_range, range("head_pan"), "arguments.pan_rad");
    if (!set("head_tilt", b.tilt_rad))
      return refuse(protocol::Reason::out_of_range, range("head_tilt"), "arguments.tilt_rad");
  } else {
    if (!set("waist", b.pitch_rad))
      return refuse(protocol::Reason::out_of_range, range("waist"), "arguments.pitch_rad");
  }
  Eigen::VectorXd speeds(target.size());
  for (size_t i = 0; i < body.joints.size(); ++i)
    speeds[static_cast<Eigen::Index>(i)] = body.joints[i].speed;
  const motion::BodyPlan plan =
      motion::plan_body_motion(measured->position, target, speeds, body.rate_hz);
  json summary = {{"planned_duration_s", plan.duration_s},
                  {"samples", plan.samples.size()},
                  {"limiting_joint", plan.limiting_joint >= 0
                                         ? json(body.joints[static_cast<size_t>(plan.limiting_joint)].name)
                                         : json(nullptr)}};
  if (plan.samples.size() < 2) {
    out.result.status = protocol::ResultStatus::answered;
    out.result.result = summary;
    out.result.result["message"] = "already there; nothing moved";
    return out;
  }
  if (safety_->plan_checks()) {
    const auto& settings = safety_->model().settings();
    // The base footprint in the floor plane, then the arms riding along at the moved mounts.
    std::vector<Eigen::Vector3d> poses;
    const int ix = joint("base_x"), iy = joint("base_y"), iyaw = joint("base_yaw");
    for (const auto& s : plan.samples) poses.emplace_back(s[ix], s[iy], s[iyaw]);
    const safety::BaseFootprint fp{body.base_half_extents, body.base_height_m};
    const auto contact =
        safety::check_base_path(fp, poses, settings.obstacles, settings.min_separation_m);
    std::optional<std::pair<safety::SafetyRejectionReason, json>> hit;
    if (contact) {
      hit = {contact->distance_m <= 0.0 ? safety::SafetyRejectionReason::collision
                                        : safety::SafetyRejectionReason::clearance,
             {{"body_a", "base"},
              {"body_b", "scene/" + contact->obstacle},
              {"distance_m", contact->distance_m},
              {"time_s", contact->sample / body.rate_hz},
              {"limit", settings.min_separation_m}}};
    }
    // The head turns inside the head obstacle and moves no arm: nothing else to check for it.
    if (!hit && b.part != Part::head) {
      auto& model = safety_->mutable_model();
      std::vector<Eigen::VectorXd> q;
      for (const auto& s : robot_.measure()) q.push_back(s.joint_pos);
      std::vector<geometry::Pose> mounts(profile.arms.size());
      safety::CollisionScratch scratch;
      // The arms riding along and the robot's own torso and head, against the scene. A pair
      // already closer than the margin at the start (a hand resting near the table) refuses
      // only a motion that brings it closer still.
      double arm_start = INFINITY, body_start = INFINITY;
      for (size_t k = 0; k < plan.samples.size() && !hit; ++k) {
        for (size_t a = 0; a < mounts.size(); ++a) mounts[a] = body.mount(a, plan.samples[k]);
        model.set_mounts(mounts);
        const auto sep = model.separation(q, settings.near_miss_m, scratch);
        const bool zone = sep.fingertip_zone.valid && sep.fingertip_zone.distance_m < 0.0;
        const safety::Separation* arm = zone ? &sep.fingertip_zone
                                        : sep.arm_scene.valid ? &sep.arm_scene
                                                              : nullptr;
        const auto own = model.body_scene_separation();
        const safety::Separation* worst = nullptr;
        if (k == 0) {
          arm_start = arm ? arm->distance_m : INFINITY;
          body_start = own.valid ? own.distance_m : INFINITY;
        }
        const double arm_limit = zone ? 0.0 : settings.min_separation_m;
        if (arm && arm->distance_m < arm_limit && arm->distance_m < arm_start - 1e-4) worst = arm;
        if (own.valid && own.distance_m < settings.min_separation_m &&
            own.distance_m < body_start - 1e-4)
          worst = &own;
        if (worst)
          hit = {worst->distance_m <= 0.0 ? safety::SafetyRejectionReason::collision
                                          : safety::SafetyRejectionReason::clearance,
                 {{"body_a", worst->a.name},
                  {"body_b", worst->b.name},
                  {"distance_m", worst->distance_m},
                  {"time_s", k / body.rate_hz},
                  {"limit", settings.min_separation_m}}};
      }
      sync_mounts();
    }
    if (hit) {
      safety_->count_rejection(hit->first);
      const std::string what = std::string(safety::to_string(hit->first));
      out.result = protocol::rejected(
          tool, {protocol::Reason::motion_not_executed,
                 "safety check (" + what + "): " + hit->second["body_a"].get<std::string>() +
                     " would come within " + std::to_string(hit->second["distance_m"].get<double>()) +
                     " m of " + hit->second["body_b"].get<std::string>() + " at t = " +
                     std::to_string(hit->second["time_s"].get<double>()) +
                     " s; choose a smaller or different move (the arms may need to be raised or "
                     "tucked first); nothing was sent",
                 "arguments"});
      out.result.result = hit->second;
      out.result.result["requested_motion"] = tool;
      out.result.result["safety_reason"] = what;
      return out;
    }
  }
  auto report = run_on_robot(out, [&] { return robot_.move_body(plan.samples, plan.rate_hz); });
  sync_mounts();
  if (report) {
    out.result.result = summary;
    if (!report->settled)
      out.result.result["message"] =
          "the body did not settle on the target within 1 s; see execution_feedback";
    out.result.execution_feedback = report->to_json();
    return out;
  }
  if (report.error().code == "invalid_command" || report.error().code == "invalid_trajectory") {
    const robot::Fault refused = *out.fault;
    out.fault.reset();
    out.result = protocol::rejected(
        tool, {protocol::Reason::motion_not_executed,
               "the robot refused the body motion (" + refused.code + ": " + refused.message +
                   "); nothing was sent",
               "arguments"});
    out.result.execution_feedback = {{"fault", refused.to_json()}};
  }
  return out;
}

Execution Executor::return_home() {
  Execution out;
  out.result.tool = "return_home";
  if (robot_.human_in_workspace()) {
    safety_->count_human_refusal();
    out.result = protocol::rejected(
        "return_home",
        {protocol::Reason::human_in_workspace,
         "a person's hand is in the shared workspace; the arms stay where they are", ""});
    return out;
  }
  const auto& profile = robot_.profile();
  const auto state = robot_.measure();
  std::vector<std::string> names;
  std::vector<Eigen::VectorXd> from, to;
  for (const auto& st : state) {
    names.push_back(st.arm);
    from.push_back(st.joint_pos);
    to.push_back(profile.home_joints);
  }
  const motion::Plan plan = joint_space_plan(profile, names, from, to);
  if (const auto v = check(plan, from); v && !v->accepted && v->rejection) {
    out.result = protocol::rejected(
        "return_home", {protocol::Reason::motion_not_executed,
                        "safety check (" + std::string(safety::to_string(v->rejection->reason)) +
                            "): " + v->rejection->message + "; nothing was sent",
                        ""});
    out.result.result = safety_details("return_home", *v->rejection);
    return out;
  }
  // Open the grippers first; a gripper that fails is a fault and nothing else moves.
  auto opened = run_on_robot(out, [&] {
    return robot_.set_gripper(std::vector<std::optional<double>>(state.size(), 1.0));
  });
  if (!opened) return out;
  const json gripper_feedback = opened->to_json();
  const double gripper_s = out.dispatch_wall_s;
  auto report = run_on_robot(out, [&] { return robot_.execute(plan); });
  out.dispatch_wall_s += gripper_s;
  if (report) {
    out.result.execution_feedback = report->to_json();
    out.result.execution_feedback["gripper"] = gripper_feedback;
  }
  return out;
}

}  // namespace gptpolicy::agent
