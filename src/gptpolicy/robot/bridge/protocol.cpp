#include "gptpolicy/robot/bridge/protocol.hpp"

#include <cmath>
#include <limits>

namespace gptpolicy::robot::bridge {
namespace {

using json = nlohmann::json;

[[noreturn]] void fail(const std::string& where, const std::string& what) {
  throw ProtocolError(where + ": " + what);
}

std::string at(const std::string& where, const char* key) {
  return where.empty() ? std::string(key) : where + "." + key;
}

const json& field(const json& obj, const char* key, const std::string& where) {
  if (!obj.is_object()) fail(where.empty() ? "message" : where, "must be an object");
  const auto it = obj.find(key);
  if (it == obj.end()) fail(at(where, key), "is missing");
  return *it;
}

const json* optional_field(const json& obj, const char* key) {
  const auto it = obj.find(key);
  return it == obj.end() || it->is_null() ? nullptr : &*it;
}

double finite(const json& v, const std::string& where) {
  if (!v.is_number()) fail(where, std::string("must be a number, got ") + v.type_name());
  const double d = v.get<double>();
  if (!std::isfinite(d)) fail(where, "must be finite");
  return d;
}

std::int64_t integer(const json& v, const std::string& where, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) fail(where, std::string("must be an integer, got ") + v.type_name());
  const bool negative = v.is_number_unsigned() ? false : v.get<std::int64_t>() < 0;
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    fail(where, "must be at most " + std::to_string(hi));
  const std::int64_t x = v.get<std::int64_t>();
  if ((negative && x < lo) || x < lo || x > hi)
    fail(where, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

const json& array(const json& v, const std::string& where, std::size_t max) {
  if (!v.is_array()) fail(where, std::string("must be an array, got ") + v.type_name());
  if (v.size() > max) fail(where, "has more than " + std::to_string(max) + " entries");
  return v;
}

Eigen::VectorXd vector(const json& v, const std::string& where, std::size_t n) {
  array(v, where, kMaxJoints);
  if (v.size() != n)
    fail(where, "must have " + std::to_string(n) + " entries, not " + std::to_string(v.size()));
  Eigen::VectorXd out(static_cast<Eigen::Index>(n));
  for (std::size_t i = 0; i < n; ++i)
    out[static_cast<Eigen::Index>(i)] = finite(v[i], where + "[" + std::to_string(i) + "]");
  return out;
}

std::vector<double> vec(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

geometry::Pose pose(const json& v, const std::string& where) {
  array(v, where, 7);
  if (v.size() != 7) fail(where, "must be [x, y, z, qx, qy, qz, qw]");
  std::array<double, 7> a{};
  for (std::size_t i = 0; i < 7; ++i) a[i] = finite(v[i], where + "[" + std::to_string(i) + "]");
  auto p = geometry::pose_from_xyzquat(a);
  if (!p) fail(where, p.error().message);
  return *p;
}

json pose_json(const geometry::Pose& p) { return geometry::to_xyzquat(p); }

std::vector<geometry::Pose> poses(const json& v, const std::string& where, std::size_t n) {
  array(v, where, kMaxArms);
  if (v.size() != n) fail(where, "must have one pose per arm (" + std::to_string(n) + ")");
  std::vector<geometry::Pose> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back(pose(v[i], where + "[" + std::to_string(i) + "]"));
  return out;
}

json poses_json(const std::vector<geometry::Pose>& ps) {
  json out = json::array();
  for (const auto& p : ps) out.push_back(pose_json(p));
  return out;
}

//! A name that is one of the expected ones, at the expected slot.
void expect_arm(const json& obj, const std::string& where, const RobotShape& shape, std::size_t i) {
  const std::string name = string_field(obj, "arm", where, 64);
  if (name != shape.arms[i])
    fail(at(where, "arm"), "must be \"" + shape.arms[i] + "\" (slot " + std::to_string(i) +
                               "), not \"" + name + "\"");
}

const json& per_arm(const json& obj, const char* key, const std::string& where,
                    const RobotShape& shape) {
  const json& a = array(field(obj, key, where), at(where, key), kMaxArms);
  if (a.size() != shape.arms.size())
    fail(at(where, key), "must have one entry per arm (" + std::to_string(shape.arms.size()) + ")");
  return a;
}

std::string slot(const std::string& where, std::size_t i) {
  return where + "[" + std::to_string(i) + "]";
}

}  // namespace

double number_field(const json& obj, const char* key, const std::string& where) {
  return finite(field(obj, key, where), at(where, key));
}

std::string string_field(const json& obj, const char* key, const std::string& where,
                         std::size_t max_length) {
  const json& v = field(obj, key, where);
  if (!v.is_string()) fail(at(where, key), std::string("must be a string, got ") + v.type_name());
  const auto& s = v.get_ref<const std::string&>();
  if (s.size() > max_length)
    fail(at(where, key), "is longer than " + std::to_string(max_length) + " bytes");
  return s;
}

bool bool_field(const json& obj, const char* key, const std::string& where) {
  const json& v = field(obj, key, where);
  if (!v.is_boolean()) fail(at(where, key), std::string("must be true or false, got ") + v.type_name());
  return v.get<bool>();
}

Message parse_message(std::string_view text) {
  if (text.size() > kMaxTextBytes)
    fail("message", "is larger than " + std::to_string(kMaxTextBytes) + " bytes");
  json j = json::parse(text.begin(), text.end(), nullptr, false);
  if (j.is_discarded()) fail("message", "is not JSON");
  if (!j.is_object()) fail("message", std::string("must be an object, got ") + j.type_name());
  Message m;
  m.type = string_field(j, "type", "", 64);
  if (const json* id = optional_field(j, "id"))
    m.id = integer(*id, "id", 0, std::numeric_limits<std::int64_t>::max());
  m.body = std::move(j);
  return m;
}

json to_wire(const Hello& h) {
  return {{"type", "hello"},     {"protocol", kProtocolName}, {"version", h.version},
          {"token", h.token},    {"client", h.client}};
}

Hello parse_hello(const json& j) {
  const std::string protocol = string_field(j, "protocol", "hello", 64);
  if (protocol != kProtocolName)
    fail("hello.protocol", "must be \"" + std::string(kProtocolName) + "\", not \"" + protocol + "\"");
  Hello h;
  h.version = static_cast<int>(integer(field(j, "version", "hello"), "hello.version", 0, 1 << 20));
  if (const json* t = optional_field(j, "token")) {
    if (!t->is_string()) fail("hello.token", "must be a string");
    h.token = t->get<std::string>();
    if (h.token.size() > 4096) fail("hello.token", "is longer than 4096 bytes");
  }
  if (optional_field(j, "client")) h.client = string_field(j, "client", "hello", 256);
  return h;
}

json to_wire(const Welcome& w) {
  json cams = json::array();
  for (const auto& c : w.cameras) cams.push_back({{"name", c.name}, {"width", c.width}, {"height", c.height}});
  json scene = nullptr;
  if (w.scene)
    scene = {{"task", w.scene->task},
             {"seed", w.scene->seed},
             {"oracle", w.scene->oracle},
             {"interactive", w.scene->interactive}};
  return {{"type", "welcome"},         {"protocol", kProtocolName},  {"version", w.version},
          {"server", w.server},        {"session", w.session},       {"profile", w.profile},
          {"arms", w.arms},            {"cameras", cams},            {"mounts", poses_json(w.mounts)},
          {"now_s", w.now_s},          {"heartbeat_s", w.heartbeat_s}, {"watchdog_s", w.watchdog_s},
          {"scene", scene}};
}

Welcome parse_welcome(const json& j) {
  const std::string protocol = string_field(j, "protocol", "welcome", 64);
  if (protocol != kProtocolName)
    fail("welcome.protocol", "must be \"" + std::string(kProtocolName) + "\"");
  Welcome w;
  w.version = static_cast<int>(integer(field(j, "version", "welcome"), "welcome.version", 0, 1 << 20));
  if (w.version != kVersion)
    fail("welcome.version", "the server speaks version " + std::to_string(w.version) +
                                ", this client " + std::to_string(kVersion));
  w.server = string_field(j, "server", "welcome", 256);
  w.session = string_field(j, "session", "welcome", 128);
  w.profile = field(j, "profile", "welcome");
  if (!w.profile.is_object()) fail("welcome.profile", "must be an object");
  string_field(w.profile, "name", "welcome.profile", 128);
  const json& arms = array(field(j, "arms", "welcome"), "welcome.arms", kMaxArms);
  if (arms.empty()) fail("welcome.arms", "must name at least one arm");
  for (std::size_t i = 0; i < arms.size(); ++i) {
    if (!arms[i].is_string() || arms[i].get_ref<const std::string&>().empty() ||
        arms[i].get_ref<const std::string&>().size() > 64)
      fail(slot("welcome.arms", i), "must be an arm name");
    w.arms.push_back(arms[i].get<std::string>());
  }
  const json& cams = array(field(j, "cameras", "welcome"), "welcome.cameras", kMaxCameras);
  for (std::size_t i = 0; i < cams.size(); ++i) {
    const std::string where = slot("welcome.cameras", i);
    CameraInfo c;
    c.name = string_field(cams[i], "name", where, 64);
    c.width = static_cast<int>(integer(field(cams[i], "width", where), at(where, "width"), 1, perception::kMaxImageSide));
    c.height = static_cast<int>(integer(field(cams[i], "height", where), at(where, "height"), 1, perception::kMaxImageSide));
    w.cameras.push_back(c);
  }
  w.mounts = poses(field(j, "mounts", "welcome"), "welcome.mounts", w.arms.size());
  w.now_s = number_field(j, "now_s", "welcome");
  w.heartbeat_s = number_field(j, "heartbeat_s", "welcome");
  w.watchdog_s = number_field(j, "watchdog_s", "welcome");
  if (w.heartbeat_s <= 0.0 || w.heartbeat_s > 60.0) fail("welcome.heartbeat_s", "must be in (0, 60]");
  if (w.watchdog_s <= 0.0 || w.watchdog_s > 600.0) fail("welcome.watchdog_s", "must be in (0, 600]");
  if (const json* s = optional_field(j, "scene")) {
    SceneInfo si;
    si.task = string_field(*s, "task", "welcome.scene", 128);
    si.seed = static_cast<std::uint32_t>(integer(field(*s, "seed", "welcome.scene"), "welcome.scene.seed", 0, 0xffffffffLL));
    si.oracle = bool_field(*s, "oracle", "welcome.scene");
    si.interactive = bool_field(*s, "interactive", "welcome.scene");
    w.scene = si;
  }
  return w;
}

namespace {

json arm_json(const ArmMeasurement& a) {
  return {{"arm", a.arm},
          {"joint_pos", vec(a.joint_pos)},
          {"joint_vel", vec(a.joint_vel)},
          {"joint_torque", vec(a.joint_torque)},
          {"tcp", pose_json(a.tcp)},
          {"gripper_m", a.gripper_m},
          {"gripper_normalized", a.gripper_normalized},
          {"gripper_command_normalized", a.gripper_command_normalized},
          {"gripper_velocity", a.gripper_velocity},
          {"gripper_torque", a.gripper_torque},
          {"gripper_contact", a.gripper_contact},
          {"stamp_s", a.stamp_s}};
}

ArmMeasurement parse_arm(const json& j, const std::string& where, const RobotShape& shape,
                         std::size_t i) {
  expect_arm(j, where, shape, i);
  ArmMeasurement a;
  const auto n = static_cast<std::size_t>(shape.dof);
  a.arm = shape.arms[i];
  a.joint_pos = vector(field(j, "joint_pos", where), at(where, "joint_pos"), n);
  a.joint_vel = vector(field(j, "joint_vel", where), at(where, "joint_vel"), n);
  a.joint_torque = vector(field(j, "joint_torque", where), at(where, "joint_torque"), n);
  a.tcp = pose(field(j, "tcp", where), at(where, "tcp"));
  a.gripper_m = number_field(j, "gripper_m", where);
  a.gripper_normalized = number_field(j, "gripper_normalized", where);
  a.gripper_command_normalized = number_field(j, "gripper_command_normalized", where);
  a.gripper_velocity = number_field(j, "gripper_velocity", where);
  a.gripper_torque = number_field(j, "gripper_torque", where);
  a.gripper_contact = bool_field(j, "gripper_contact", where);
  a.stamp_s = number_field(j, "stamp_s", where);
  return a;
}

json body_json(const BodyMeasurement& b) {
  return {{"position", vec(b.position)}, {"velocity", vec(b.velocity)}, {"stamp_s", b.stamp_s}};
}

}  // namespace

json to_wire(const State& s) {
  json arms = json::array();
  for (const auto& a : s.arms) arms.push_back(arm_json(a));
  return {{"type", "state"},
          {"arms", arms},
          {"body", s.body ? body_json(*s.body) : json(nullptr)},
          {"mounts", poses_json(s.mounts)},
          {"human_in_workspace", s.human_in_workspace},
          {"stamp_s", s.stamp_s},
          {"now_s", s.now_s},
          {"monitor", s.monitor ? to_wire(*s.monitor) : json(nullptr)}};
}

State parse_state(const json& j, const RobotShape& shape) {
  State s;
  const json& arms = per_arm(j, "arms", "state", shape);
  for (std::size_t i = 0; i < arms.size(); ++i)
    s.arms.push_back(parse_arm(arms[i], slot("state.arms", i), shape, i));
  if (const json* b = optional_field(j, "body")) {
    if (shape.body_joints.empty()) fail("state.body", "this robot has no mobile body");
    BodyMeasurement m;
    const auto n = shape.body_joints.size();
    m.position = vector(field(*b, "position", "state.body"), "state.body.position", n);
    m.velocity = vector(field(*b, "velocity", "state.body"), "state.body.velocity", n);
    m.stamp_s = number_field(*b, "stamp_s", "state.body");
    s.body = m;
  } else if (!shape.body_joints.empty()) {
    fail("state.body", "is missing (the robot has a mobile body)");
  }
  s.mounts = poses(field(j, "mounts", "state"), "state.mounts", shape.arms.size());
  s.human_in_workspace = bool_field(j, "human_in_workspace", "state");
  s.stamp_s = number_field(j, "stamp_s", "state");
  s.now_s = number_field(j, "now_s", "state");
  if (const json* m = optional_field(j, "monitor")) s.monitor = parse_counters(*m);
  return s;
}

json to_wire(const FramesHeader& f) {
  json frames = json::array();
  for (const auto& h : f.frames)
    frames.push_back({{"camera", h.camera},
                      {"width", h.width},
                      {"height", h.height},
                      {"capture_s", h.capture_s},
                      {"bytes", h.bytes},
                      {"encoding", "jpeg"},
                      {"model", h.model.to_json()}});
  return {{"type", "frames"}, {"frames", frames}, {"now_s", f.now_s}};
}

FramesHeader parse_frames(const json& j, const RobotShape& shape) {
  FramesHeader out;
  const json& frames = array(field(j, "frames", "frames"), "frames.frames", kMaxCameras);
  if (frames.size() != shape.cameras.size())
    fail("frames.frames", "must have one entry per camera (" + std::to_string(shape.cameras.size()) + ")");
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const std::string where = slot("frames.frames", i);
    const json& f = frames[i];
    FrameHeader h;
    h.camera = string_field(f, "camera", where, 64);
    if (h.camera != shape.cameras[i])
      fail(at(where, "camera"), "must be \"" + shape.cameras[i] + "\", not \"" + h.camera + "\"");
    if (string_field(f, "encoding", where, 16) != "jpeg") fail(at(where, "encoding"), "must be \"jpeg\"");
    h.width = static_cast<int>(integer(field(f, "width", where), at(where, "width"), 1, perception::kMaxImageSide));
    h.height = static_cast<int>(integer(field(f, "height", where), at(where, "height"), 1, perception::kMaxImageSide));
    h.capture_s = number_field(f, "capture_s", where);
    h.bytes = static_cast<std::size_t>(integer(field(f, "bytes", where), at(where, "bytes"), 1, kMaxBinaryBytes));
    const std::string mw = at(where, "model");
    const json& m = field(f, "model", where);
    h.model.name = string_field(m, "name", mw, 64);
    if (h.model.name != h.camera) fail(at(mw, "name"), "must be the frame's camera");
    h.model.width = static_cast<int>(integer(field(m, "width", mw), at(mw, "width"), 1, perception::kMaxImageSide));
    h.model.height = static_cast<int>(integer(field(m, "height", mw), at(mw, "height"), 1, perception::kMaxImageSide));
    if (h.model.width != h.width || h.model.height != h.height)
      fail(mw, "its size must be the image's");
    const Eigen::VectorXd k = vector(field(m, "K", mw), at(mw, "K"), 4);
    if (k[0] <= 0.0 || k[1] <= 0.0) fail(at(mw, "K"), "fx and fy must be positive");
    h.model.fx = k[0];
    h.model.fy = k[1];
    h.model.cx = k[2];
    h.model.cy = k[3];
    const Eigen::VectorXd d = vector(field(m, "dist", mw), at(mw, "dist"), 5);
    h.model.distortion = {d[0], d[1], d[2], d[3], d[4]};
    h.model.world_from_camera =
        pose(field(m, "world_from_camera_xyzquat", mw), at(mw, "world_from_camera_xyzquat"));
    out.frames.push_back(std::move(h));
  }
  out.now_s = number_field(j, "now_s", "frames");
  return out;
}

json to_wire(const motion::Plan& plan) {
  json arms = json::array();
  for (const auto& a : plan.arms) {
    json joints = json::array();
    if (a.moves)
      for (const auto& q : a.joints) joints.push_back(vec(q));
    arms.push_back({{"arm", a.arm}, {"moves", a.moves}, {"times", a.moves ? json(a.times) : json::array()},
                    {"joints", joints}});
  }
  return {{"duration_s", plan.duration_s},
          {"start_delay_s", plan.start_delay_s},
          {"final_hold_s", plan.final_hold_s},
          {"arms", arms}};
}

motion::Plan parse_plan(const json& j, const RobotShape& shape) {
  motion::Plan p;
  p.accepted = true;
  p.duration_s = number_field(j, "duration_s", "plan");
  p.start_delay_s = number_field(j, "start_delay_s", "plan");
  p.final_hold_s = number_field(j, "final_hold_s", "plan");
  if (p.duration_s < 0.0 || p.start_delay_s < 0.0 || p.final_hold_s < 0.0)
    fail("plan", "durations must not be negative");
  // No robot plays minutes of trajectory from one request; a huge hold is a memory attack.
  if (p.duration_s > kMaxPlanSeconds || p.start_delay_s > kMaxPlanSeconds ||
      p.final_hold_s > kMaxPlanSeconds)
    fail("plan", "durations must be at most " + std::to_string(static_cast<int>(kMaxPlanSeconds)) + " s");
  const json& arms = per_arm(j, "arms", "plan", shape);
  std::size_t total = 0;
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const std::string where = slot("plan.arms", i);
    expect_arm(arms[i], where, shape, i);
    motion::ArmPlan a;
    a.arm = shape.arms[i];
    a.moves = bool_field(arms[i], "moves", where);
    const json& times = array(field(arms[i], "times", where), at(where, "times"), kMaxSamples);
    const json& joints = array(field(arms[i], "joints", where), at(where, "joints"), kMaxSamples);
    total += times.size();
    if (total > kMaxSamples) fail("plan", "has more than " + std::to_string(kMaxSamples) + " samples");
    if (!a.moves) {
      if (!times.empty() || !joints.empty()) fail(where, "an arm that does not move has no samples");
    } else {
      if (times.size() < 2) fail(at(where, "times"), "a moving arm needs at least two samples");
      if (joints.size() != times.size()) fail(at(where, "joints"), "must have one entry per time");
      double last = -1.0;
      for (std::size_t k = 0; k < times.size(); ++k) {
        const double t = finite(times[k], slot(at(where, "times"), k));
        if (k == 0 && t != 0.0) fail(at(where, "times[0]"), "must be 0 (the measured start)");
        if (k > 0 && t <= last) fail(slot(at(where, "times"), k), "times must increase");
        last = t;
        a.times.push_back(t);
        a.joints.push_back(vector(joints[k], slot(at(where, "joints"), k), static_cast<std::size_t>(shape.dof)));
      }
      if (last > p.duration_s + 1e-9) fail(at(where, "times"), "end after duration_s");
      a.segment_end = {static_cast<int>(a.times.size()) - 1};
    }
    p.arms.push_back(std::move(a));
  }
  return p;
}

json to_wire(const Feedback& f) {
  json meas = json::array();
  for (const auto& q : f.measured) meas.push_back(vec(q));
  return {{"type", "feedback"}, {"stamp_s", f.stamp_s}, {"now_s", f.now_s}, {"measured", meas}};
}

Feedback parse_feedback(const json& j, const RobotShape& shape) {
  Feedback f;
  f.stamp_s = number_field(j, "stamp_s", "feedback");
  f.now_s = number_field(j, "now_s", "feedback");
  const json& a = per_arm(j, "measured", "feedback", shape);
  for (std::size_t i = 0; i < a.size(); ++i)
    f.measured.push_back(vector(a[i], slot("feedback.measured", i), static_cast<std::size_t>(shape.dof)));
  return f;
}

json to_wire(const safety::SafetyCounters& c) { return c.to_json(); }

safety::SafetyCounters parse_counters(const json& j) {
  safety::SafetyCounters c;
  const auto count = [&](const char* key) {
    return static_cast<int>(integer(field(j, key, "monitor"), at("monitor", key), 0, 1 << 30));
  };
  c.interventions = count("interventions");
  c.arm_arm_contacts = count("arm_arm_contacts");
  c.near_misses = count("near_misses");
  c.human_stops = count("human_stops");
  if (const json* d = optional_field(j, "min_separation_m")) c.min_separation_m = finite(*d, "monitor.min_separation_m");
  return c;
}

namespace {

json settle_json(const motion::SettleReport& s) {
  json j = s.to_json();
  return j;
}

motion::SettleReport parse_settle(const json& j, const std::string& where) {
  motion::SettleReport s;
  s.settled = bool_field(j, "settled", where);
  s.timed_out = bool_field(j, "timed_out", where);
  const std::string method = string_field(j, "method", where, 32);
  bool known = false;
  for (auto m : {motion::SettleMethod::span, motion::SettleMethod::speed, motion::SettleMethod::final_hold})
    if (method == motion::to_string(m)) {
      s.method = m;
      known = true;
    }
  if (!known) fail(at(where, "method"), "is not a settling method");
  s.max_joint_residual_rad = number_field(j, "max_joint_residual_rad", where);
  s.max_joint_velocity_radps = number_field(j, "max_joint_velocity_radps", where);
  s.span_rad = number_field(j, "span_rad", where);
  s.samples = static_cast<int>(integer(field(j, "samples", where), at(where, "samples"), 0, 1 << 30));
  s.window_s = number_field(j, "window_s", where);
  s.elapsed_s = number_field(j, "elapsed_s", where);
  s.target_incomplete = bool_field(j, "target_incomplete", where);
  return s;
}

}  // namespace

json to_wire(const ExecutionReport& r) {
  json arms = json::array();
  for (const auto& a : r.arms)
    arms.push_back({{"arm", a.arm},
                    {"moved", a.moved},
                    {"requested_joints", vec(a.requested_joints)},
                    {"submitted_joints", vec(a.submitted_joints)},
                    {"measured_joints", vec(a.measured_joints)},
                    {"requested_tcp", pose_json(a.requested_tcp)},
                    {"measured_tcp", pose_json(a.measured_tcp)},
                    {"max_tracking_error_rad", a.max_tracking_error_rad},
                    {"settle", settle_json(a.settle)}});
  return {{"started_s", r.started_s},
          {"finished_s", r.finished_s},
          {"arms", arms},
          {"safety_stop", r.safety_stop ? r.safety_stop->to_json() : json(nullptr)}};
}

ExecutionReport parse_execution(const json& j, const RobotShape& shape) {
  ExecutionReport r;
  r.started_s = number_field(j, "started_s", "report");
  r.finished_s = number_field(j, "finished_s", "report");
  const json& arms = per_arm(j, "arms", "report", shape);
  const auto n = static_cast<std::size_t>(shape.dof);
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const std::string where = slot("report.arms", i);
    const json& a = arms[i];
    expect_arm(a, where, shape, i);
    ArmExecution e;
    e.arm = shape.arms[i];
    e.moved = bool_field(a, "moved", where);
    e.requested_joints = vector(field(a, "requested_joints", where), at(where, "requested_joints"), n);
    e.submitted_joints = vector(field(a, "submitted_joints", where), at(where, "submitted_joints"), n);
    e.measured_joints = vector(field(a, "measured_joints", where), at(where, "measured_joints"), n);
    e.requested_tcp = pose(field(a, "requested_tcp", where), at(where, "requested_tcp"));
    e.measured_tcp = pose(field(a, "measured_tcp", where), at(where, "measured_tcp"));
    e.max_tracking_error_rad = number_field(a, "max_tracking_error_rad", where);
    e.settle = parse_settle(field(a, "settle", where), at(where, "settle"));
    r.arms.push_back(std::move(e));
  }
  if (const json* s = optional_field(j, "safety_stop")) {
    safety::Intervention iv;
    iv.reason = string_field(*s, "reason", "report.safety_stop", 64);
    iv.body_a = string_field(*s, "body_a", "report.safety_stop", 128);
    iv.body_b = string_field(*s, "body_b", "report.safety_stop", 128);
    iv.separation_m = number_field(*s, "separation_m", "report.safety_stop");
    iv.time_s = number_field(*s, "time_s", "report.safety_stop");
    r.safety_stop = iv;
  }
  return r;
}

json to_wire(const GripperReport& r) {
  json arms = json::array();
  for (const auto& a : r.arms)
    arms.push_back({{"arm", a.arm},
                    {"requested", a.requested ? json(*a.requested) : json(nullptr)},
                    {"submitted", a.submitted},
                    {"measured", a.measured},
                    {"residual", a.residual},
                    {"torque", a.torque},
                    {"contact", a.contact}});
  return {{"arms", arms}};
}

GripperReport parse_gripper(const json& j, const RobotShape& shape) {
  GripperReport r;
  const json& arms = per_arm(j, "arms", "gripper", shape);
  for (std::size_t i = 0; i < arms.size(); ++i) {
    const std::string where = slot("gripper.arms", i);
    expect_arm(arms[i], where, shape, i);
    GripperExecution g;
    g.arm = shape.arms[i];
    if (const json* q = optional_field(arms[i], "requested")) g.requested = finite(*q, at(where, "requested"));
    g.submitted = number_field(arms[i], "submitted", where);
    g.measured = number_field(arms[i], "measured", where);
    g.residual = number_field(arms[i], "residual", where);
    g.torque = number_field(arms[i], "torque", where);
    g.contact = bool_field(arms[i], "contact", where);
    r.arms.push_back(g);
  }
  return r;
}

json to_wire(const BodyExecution& b) {
  return {{"joints", b.joints},
          {"requested", vec(b.requested)},
          {"measured", vec(b.measured)},
          {"max_tracking_error", b.max_tracking_error},
          {"settled", b.settled},
          {"started_s", b.started_s},
          {"finished_s", b.finished_s}};
}

BodyExecution parse_body_execution(const json& j, const RobotShape& shape) {
  if (shape.body_joints.empty()) fail("body", "this robot has no mobile body");
  BodyExecution b;
  const json& names = array(field(j, "joints", "body"), "body.joints", kMaxJoints);
  if (names != json(shape.body_joints)) fail("body.joints", "must be the body's joints in order");
  b.joints = shape.body_joints;
  b.requested = vector(field(j, "requested", "body"), "body.requested", b.joints.size());
  b.measured = vector(field(j, "measured", "body"), "body.measured", b.joints.size());
  b.max_tracking_error = number_field(j, "max_tracking_error", "body");
  b.settled = bool_field(j, "settled", "body");
  b.started_s = number_field(j, "started_s", "body");
  b.finished_s = number_field(j, "finished_s", "body");
  return b;
}

json to_wire(const Fault& f) { return {{"code", f.code}, {"message", f.message}, {"arm", f.arm}}; }

Fault parse_fault(const json& j) {
  Fault f;
  f.code = string_field(j, "code", "fault", 64);
  if (f.code.empty() || f.code.find_first_not_of("abcdefghijklmnopqrstuvwxyz_") != std::string::npos)
    fail("fault.code", "must be a lower-case code");
  f.message = string_field(j, "message", "fault", 4096);
  if (optional_field(j, "arm")) f.arm = string_field(j, "arm", "fault", 64);
  return f;
}

std::vector<geometry::Pose> parse_mounts(const json& j, const RobotShape& shape) {
  return poses(j, "mounts", shape.arms.size());
}

std::vector<std::optional<double>> parse_openings(const json& j, const RobotShape& shape) {
  const json& a = per_arm(j, "openings", "gripper", shape);
  std::vector<std::optional<double>> out;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].is_null()) {
      out.emplace_back();
      continue;
    }
    const double x = finite(a[i], slot("gripper.openings", i));
    if (x < 0.0 || x > 1.0) fail(slot("gripper.openings", i), "must be in [0, 1]");
    out.emplace_back(x);
  }
  return out;
}

BodyRequest parse_body_request(const json& j, const RobotShape& shape) {
  if (shape.body_joints.empty()) fail("body", "this robot has no mobile body");
  BodyRequest r;
  r.rate_hz = number_field(j, "rate_hz", "body");
  if (r.rate_hz <= 0.0 || r.rate_hz > 10000.0) fail("body.rate_hz", "must be in (0, 10000]");
  const json& refs = array(field(j, "references", "body"), "body.references", kMaxSamples);
  if (refs.empty()) fail("body.references", "must not be empty");
  for (std::size_t k = 0; k < refs.size(); ++k)
    r.references.push_back(vector(refs[k], slot("body.references", k), shape.body_joints.size()));
  return r;
}

TaskCheckMessage parse_task_check(const json& j) {
  TaskCheckMessage c;
  c.has_criterion = bool_field(j, "has_criterion", "check");
  c.success = bool_field(j, "success", "check");
  c.progress = number_field(j, "progress", "check");
  if (c.progress < 0.0 || c.progress > 1.0) fail("check.progress", "must be in [0, 1]");
  if (const json* d = optional_field(j, "details")) {
    if (!d->is_object()) fail("check.details", "must be an object");
    c.details = *d;
  }
  return c;
}

std::vector<SpokenLine> parse_messages(const json& j) {
  std::vector<SpokenLine> out;
  const json& a = array(field(j, "messages", "messages"), "messages.messages", 1024);
  for (std::size_t i = 0; i < a.size(); ++i) {
    const std::string where = slot("messages.messages", i);
    out.push_back({number_field(a[i], "t_s", where), string_field(a[i], "text", where, 16384)});
  }
  return out;
}

}  // namespace gptpolicy::robot::bridge
