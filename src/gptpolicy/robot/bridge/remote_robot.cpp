#include "gptpolicy/robot/bridge/remote_robot.hpp"

#include <chrono>
#include <cmath>
#include <thread>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::robot::bridge {

using nlohmann::json;

namespace {

bool is_heartbeat(const Frame& f) {
  // Heartbeats carry no id and need no answer; they only show the peer is alive.
  if (f.binary || f.data.size() > 256) return false;
  try {
    return parse_message(f.data).type == "heartbeat";
  } catch (const ProtocolError&) {
    return false;
  }
}

//! A relative path inside the assets: a server names model files, never reads ours elsewhere.
void check_asset_path(const json& profile, const char* key) {
  const auto it = profile.find(key);
  if (it == profile.end() || !it->is_string()) return;
  const std::string p = it->get<std::string>();
  if (p.empty() || p[0] == '/' || p.find("..") != std::string::npos)
    throw std::runtime_error(std::string("the server's profile names ") + key + " \"" + p +
                             "\": only a path inside assets/ is accepted");
}

double elapsed_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

json RemoteStats::to_json() const {
  return {{"reconnects", reconnects}, {"requests", requests}, {"feedback", feedback},
          {"bytes_in", bytes_in},     {"bytes_out", bytes_out}};
}

RemoteRobot::RemoteRobot(Endpoint endpoint, RemoteOptions options)
    : endpoint_(std::move(endpoint)), options_(std::move(options)) {}

RemoteRobot::~RemoteRobot() {
  if (conn_) conn_->close();
}

std::unique_ptr<RemoteRobot> RemoteRobot::connect(const Endpoint& endpoint, RemoteOptions options) {
  std::unique_ptr<RemoteRobot> r(new RemoteRobot(endpoint, std::move(options)));
  r->open();
  return r;
}

void RemoteRobot::open() {
  const std::string where = "robot server " + endpoint_.to_string();
  // The connection is kept only once its welcome is checked: a refused or restarted server
  // never becomes this robot's connection.
  std::unique_ptr<Connection> conn = Connection::connect(endpoint_, options_.connect_timeout_s);
  conn->set_filter(is_heartbeat);
  Hello hello;
  hello.token = options_.token;
  hello.client = options_.client;
  {
    std::string text = to_wire(hello).dump();
    stats_.bytes_out += static_cast<std::int64_t>(text.size());
    conn->send_text(std::move(text));
  }
  std::optional<Frame> f = conn->receive(options_.request_timeout_s);
  if (!f) throw std::runtime_error(where + ": no welcome within " +
                                   std::to_string(options_.request_timeout_s) + " s");
  if (f->binary) throw std::runtime_error(where + ": answered hello with a binary frame");
  stats_.bytes_in += static_cast<std::int64_t>(f->data.size());
  Welcome w;
  try {
    const Message m = parse_message(f->data);
    if (m.type == "error")
      throw std::runtime_error(where + " refused the connection: " +
                               string_field(m.body, "code", "error", 64) + ": " +
                               string_field(m.body, "message", "error"));
    if (m.type != "welcome") throw ProtocolError("answered hello with \"" + m.type + "\"");
    w = parse_welcome(m.body);
  } catch (const ProtocolError& e) {
    throw std::runtime_error(where + ": " + e.what());
  }
  if (!welcome_.session.empty() && w.session != welcome_.session)
    throw std::runtime_error(where + ": the server restarted (session " + w.session + ", was " +
                             welcome_.session + "): the robot's state is unknown");
  if (welcome_.session.empty()) {
    json p = w.profile;
    // The server's cameras are calibrated on its side; every frame brings its camera model.
    p.erase("camera_calibration");
    check_asset_path(p, "urdf");
    check_asset_path(p, "mjcf");
    if (p.contains("body") && p["body"].is_object()) check_asset_path(p["body"], "mjcf");
    try {
      profile_ = parse_robot_profile(p, where);
    } catch (const std::exception& e) {
      throw std::runtime_error(where + ": its profile: " + e.what());
    }
    std::vector<std::string> names;
    for (const auto& a : profile_.arms) names.push_back(a.name);
    if (names != w.arms) throw std::runtime_error(where + ": its arms are not its profile's");
    std::vector<std::string> cams;
    for (const auto& c : w.cameras) {
      cams.push_back(c.name);
      if (c.width != profile_.image_width || c.height != profile_.image_height)
        throw std::runtime_error(where + ": camera " + c.name + " is not the profile's size");
    }
    if (cams != profile_.cameras)
      throw std::runtime_error(where + ": its cameras are not its profile's");
    shape_.arms = names;
    shape_.dof = profile_.model.dof();
    shape_.cameras = cams;
    shape_.body_joints.clear();
    if (profile_.body)
      for (const auto& j : profile_.body->joints) shape_.body_joints.push_back(j.name);
    mounts_ = w.mounts;
    now_s_ = w.now_s;
  }
  welcome_ = std::move(w);
  conn_ = std::move(conn);
  // The server's watchdog holds the robot when this side goes quiet; heartbeats keep it
  // informed while the model thinks.
  conn_->start_heartbeat(std::min(0.5, welcome_.watchdog_s / 4.0),
                         [] { return std::string(R"({"type":"heartbeat"})"); });
}

void RemoteRobot::send(const json& j) {
  std::string text = j.dump();
  stats_.bytes_out += static_cast<std::int64_t>(text.size());
  conn_->send_text(std::move(text));
}

void RemoteRobot::drop(const std::string&) {
  if (conn_) conn_->close();
  conn_.reset();
}

Message RemoteRobot::exchange_once(const json& request, double timeout_s, std::int64_t id) {
  send(request);
  ++stats_.requests;
  auto last = std::chrono::steady_clock::now();
  for (;;) {
    const double left = timeout_s - elapsed_since(last);
    if (left <= 0.0)
      throw ConnectionClosed("no reply to \"" + request.value("type", "") + "\" within " +
                             std::to_string(timeout_s) + " s");
    std::optional<Frame> f = conn_->receive(left);
    if (!f) continue;
    stats_.bytes_in += static_cast<std::int64_t>(f->data.size());
    if (f->binary) throw ProtocolError("message: a binary frame where a reply was expected");
    Message m = parse_message(f->data);
    if (m.type == "feedback") {  // a hold or a gripper move reports progress too
      ++stats_.feedback;
      last = std::chrono::steady_clock::now();
      const Feedback fb = parse_feedback(m.body, shape_);
      check_fresh(fb.stamp_s, fb.now_s, "feedback", "arms");
      continue;
    }
    if (m.id != id)
      throw ProtocolError("id: a reply to request " + std::to_string(m.id) + " while waiting for " +
                          std::to_string(id));
    if (m.type == "error")
      throw std::runtime_error("robot server refused \"" + request.value("type", "") + "\": " +
                               string_field(m.body, "code", "error", 64) + ": " +
                               string_field(m.body, "message", "error"));
    if (m.type != "result" && m.type != "fault")
      throw ProtocolError("type: \"" + m.type + "\" is not a reply");
    if (const auto it = m.body.find("now_s"); it != m.body.end() && !it->is_null())
      now_s_ = number_field(m.body, "now_s", m.type);
    if (const auto it = m.body.find("monitor"); it != m.body.end() && !it->is_null())
      monitor_ = parse_counters(*it);
    return m;
  }
}

void RemoteRobot::reconnect(int attempt) {
  if (conn_) return;
  if (attempt > 0)
    std::this_thread::sleep_for(std::chrono::duration<double>(options_.reconnect_delay_s));
  open();
  ++stats_.reconnects;
}

Message RemoteRobot::exchange(json request, double timeout_s, bool idempotent) {
  const std::string type = request.value("type", "");
  const int attempts = idempotent ? 1 + std::max(0, options_.reconnect_attempts) : 1;
  std::string last_error;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    try {
      reconnect(attempt);
      const std::int64_t id = next_id_++;
      request["id"] = id;
      return exchange_once(request, timeout_s, id);
    } catch (const ConnectionClosed& e) {
      last_error = e.what();
      drop(last_error);
    } catch (const ProtocolError& e) {
      drop(e.what());
      throw std::runtime_error("robot bridge: the server's reply to \"" + type +
                               "\" is malformed: " + e.what());
    }
  }
  throw std::runtime_error("robot bridge: \"" + type + "\" failed: " + last_error);
}

void RemoteRobot::check_fresh(double stamp_s, double now_s, const std::string& what,
                              const std::string& stream) {
  if (now_s - stamp_s > options_.max_age_s)
    throw ProtocolError(what + ": stale: measured at " + std::to_string(stamp_s) + " s, sent at " +
                        std::to_string(now_s) + " s, more than " +
                        std::to_string(options_.max_age_s) + " s old");
  // Each stream's own clock must not go back (a camera may lag the joints, not itself).
  auto [it, fresh] = last_stamp_s_.try_emplace(stream, stamp_s);
  if (!fresh && stamp_s + 1e-9 < it->second)
    throw ProtocolError(what + ": stale: measured at " + std::to_string(stamp_s) +
                        " s, before the measurement already received (" +
                        std::to_string(it->second) + " s)");
  it->second = std::max(it->second, stamp_s);
  now_s_ = now_s;
}

void RemoteRobot::apply_state(const State& s) {
  check_fresh(s.stamp_s, s.now_s, "state", "arms");
  mounts_ = s.mounts;
  human_ = s.human_in_workspace;
  if (s.monitor) monitor_ = s.monitor;
}

std::vector<ArmMeasurement> RemoteRobot::measure() {
  const Message m = exchange({{"type", "measure"}}, options_.request_timeout_s, true);
  try {
    const State s = parse_state(m.body, shape_);
    apply_state(s);
    return s.arms;
  } catch (const ProtocolError& e) {
    drop(e.what());
    throw std::runtime_error(std::string("robot bridge: measure: ") + e.what());
  }
}

std::optional<BodyMeasurement> RemoteRobot::measure_body() {
  if (shape_.body_joints.empty()) return std::nullopt;
  const Message m = exchange({{"type", "measure"}}, options_.request_timeout_s, true);
  try {
    const State s = parse_state(m.body, shape_);
    apply_state(s);
    return s.body;
  } catch (const ProtocolError& e) {
    drop(e.what());
    throw std::runtime_error(std::string("robot bridge: measure: ") + e.what());
  }
}

bool RemoteRobot::human_in_workspace() const {
  // A live reading, as the in-process sensor is: the executor asks right before it moves.
  auto* self = const_cast<RemoteRobot*>(this);
  self->measure();
  return human_;
}

std::vector<CameraFrame> RemoteRobot::capture() {
  const int attempts = 1 + std::max(0, options_.reconnect_attempts);
  std::string last_error;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    try {
      reconnect(attempt);
      const std::int64_t id = next_id_++;
      const Message m = exchange_once(
          {{"type", "capture"}, {"id", id}, {"jpeg_quality", options_.jpeg_quality}},
          options_.request_timeout_s, id);
      const FramesHeader h = parse_frames(m.body, shape_);
      std::vector<CameraFrame> out;
      for (const auto& fh : h.frames) {
        std::optional<Frame> f = conn_->receive(options_.request_timeout_s);
        if (!f) throw ConnectionClosed("frame of camera " + fh.camera + " did not come");
        if (!f->binary) throw ProtocolError("frames: a text frame where camera " + fh.camera + "'s JPEG was expected");
        stats_.bytes_in += static_cast<std::int64_t>(f->data.size());
        if (f->data.size() != fh.bytes)
          throw ProtocolError("frames: camera " + fh.camera + " sent " + std::to_string(f->data.size()) +
                              " bytes, its header said " + std::to_string(fh.bytes));
        check_fresh(fh.capture_s, h.now_s, "frame of camera " + fh.camera, "camera:" + fh.camera);
        CameraFrame c;
        c.camera = fh.camera;
        c.model = fh.model;
        c.capture_s = fh.capture_s;
        try {
          c.image = perception::decode_jpeg(std::vector<std::uint8_t>(f->data.begin(), f->data.end()));
        } catch (const std::exception& e) {
          throw ProtocolError("frames: camera " + fh.camera + ": " + e.what());
        }
        if (c.image.width != fh.width || c.image.height != fh.height)
          throw ProtocolError("frames: camera " + fh.camera + "'s JPEG is not its header's size");
        out.push_back(std::move(c));
      }
      return out;
    } catch (const ConnectionClosed& e) {
      last_error = e.what();
      drop(last_error);
    } catch (const ProtocolError& e) {
      drop(e.what());
      throw std::runtime_error(std::string("robot bridge: capture: ") + e.what());
    }
  }
  throw std::runtime_error("robot bridge: capture failed: " + last_error);
}

Expected<json, Fault> RemoteRobot::motion(json request, double expected_s) {
  const std::string type = request.value("type", "");
  const auto fault = [&](const std::string& code, const std::string& why) {
    return unexpected(abandon(code, type + ": " + why));
  };
  try {
    if (!conn_) {
      open();
      ++stats_.reconnects;
    }
  } catch (const std::exception& e) {
    return unexpected(Fault{"bridge_disconnected", std::string("robot bridge: ") + e.what(), ""});
  }
  // As in-process: an interrupt before the motion starts means it never starts.
  if (interrupt::requested())
    return unexpected(Fault{"interrupted", "the operator interrupted the motion", ""});
  const std::int64_t id = next_id_++;
  request["id"] = id;
  try {
    send(request);
    ++stats_.requests;
    auto last = std::chrono::steady_clock::now();
    const auto started = last;
    std::optional<std::chrono::steady_clock::time_point> stop_sent;
    for (;;) {
      // Until the motion's reply comes (its own: interrupted), the stop is said again.
      if (interrupt::requested() && (!stop_sent || elapsed_since(*stop_sent) > 0.5)) {
        send({{"type", "stop"}, {"id", 0}});
        stop_sent = std::chrono::steady_clock::now();
      }
      const double quiet = elapsed_since(last);
      if (quiet > options_.stall_timeout_s)
        return fault("bridge_stall", "no feedback from the robot server for " +
                                         std::to_string(quiet) + " s (limit " +
                                         std::to_string(options_.stall_timeout_s) +
                                         " s); a stop was sent and the connection dropped");
      // A stuck server never holds the client past the motion's own length and the limit.
      if (elapsed_since(started) > expected_s + 60.0 + options_.request_timeout_s)
        return fault("bridge_stall", "the motion has not ended " + std::to_string(elapsed_since(started)) + " s after it was sent");
      std::optional<Frame> f = conn_->receive(std::min(0.05, options_.stall_timeout_s));
      if (!f) continue;
      stats_.bytes_in += static_cast<std::int64_t>(f->data.size());
      if (f->binary) throw ProtocolError("message: a binary frame during a motion");
      Message m = parse_message(f->data);
      if (m.type == "feedback") {
        ++stats_.feedback;
        const Feedback fb = parse_feedback(m.body, shape_);
        check_fresh(fb.stamp_s, fb.now_s, "feedback", "arms");
        last = std::chrono::steady_clock::now();
        continue;
      }
      if (m.id != id)
        throw ProtocolError("id: a reply to request " + std::to_string(m.id) + " during request " +
                            std::to_string(id));
      if (const auto it = m.body.find("now_s"); it != m.body.end() && !it->is_null())
        now_s_ = number_field(m.body, "now_s", m.type);
      if (const auto it = m.body.find("monitor"); it != m.body.end() && !it->is_null())
        monitor_ = parse_counters(*it);
      if (m.type == "fault") return unexpected(parse_fault(m.body.contains("fault") ? m.body["fault"] : json()));
      if (m.type == "error")
        return fault("bridge_protocol", "the server refused the request: " +
                                            string_field(m.body, "code", "error", 64) + ": " +
                                            string_field(m.body, "message", "error"));
      if (m.type != "result") throw ProtocolError("type: \"" + m.type + "\" is not a reply");
      return m.body;
    }
  } catch (const ConnectionClosed& e) {
    return fault("bridge_disconnected", e.what());
  } catch (const ProtocolError& e) {
    const std::string what = e.what();
    return fault(what.find("stale") != std::string::npos ? "bridge_stale" : "bridge_protocol", what);
  } catch (const nlohmann::json::exception& e) {
    return fault("bridge_protocol", e.what());
  }
}

Fault RemoteRobot::abandon(const std::string& code, const std::string& why) {
  // The server's own watchdog holds the robot once this side is gone; a stop goes first.
  if (conn_) {
    try {
      send({{"type", "stop"}, {"id", 0}});
    } catch (const std::exception&) {
    }
  }
  drop(why);
  return Fault{code, "robot bridge: " + why, ""};
}

Expected<ExecutionReport, Fault> RemoteRobot::execute(const motion::Plan& plan) {
  if (!plan.accepted)
    return unexpected(Fault{"invalid_trajectory", "the plan was not accepted", ""});
  auto r = motion({{"type", "execute"}, {"plan", to_wire(plan)}},
                  plan.start_delay_s + plan.duration_s + plan.final_hold_s);
  if (!r) return unexpected(r.error());
  try {
    return parse_execution((*r).contains("report") ? (*r)["report"] : json(), shape_);
  } catch (const ProtocolError& e) {
    return unexpected(abandon("bridge_protocol", std::string("execute: ") + e.what()));
  }
}

Expected<GripperReport, Fault> RemoteRobot::set_gripper(const std::vector<std::optional<double>>& openings) {
  json o = json::array();
  for (const auto& x : openings) o.push_back(x ? json(*x) : json(nullptr));
  auto r = motion({{"type", "gripper"}, {"openings", o}}, 5.0);
  if (!r) return unexpected(r.error());
  try {
    return parse_gripper((*r).contains("report") ? (*r)["report"] : json(), shape_);
  } catch (const ProtocolError& e) {
    return unexpected(abandon("bridge_protocol", std::string("gripper: ") + e.what()));
  }
}

void RemoteRobot::hold(double seconds) {
  auto r = motion({{"type", "hold"}, {"seconds", seconds}}, seconds);
  if (!r) throw std::runtime_error(r.error().message);
}

void RemoteRobot::stop() {
  // One reconnection at most: a stop must not wait through every retry.
  for (int attempt = 0; attempt < 2; ++attempt) {
    try {
      if (!conn_) {
        open();
        ++stats_.reconnects;
      }
      const std::int64_t id = next_id_++;
      exchange_once({{"type", "stop"}, {"id", id}}, options_.request_timeout_s, id);
      return;
    } catch (const std::exception& e) {
      drop(e.what());
    }
  }
  // Nothing more to do from here: the server's watchdog holds a robot nobody talks to.
}

Expected<BodyExecution, Fault> RemoteRobot::move_body(const std::vector<Eigen::VectorXd>& references,
                                                      double rate_hz) {
  if (shape_.body_joints.empty())
    return unexpected(Fault{"invalid_command", "this robot has no mobile body", ""});
  json refs = json::array();
  for (const auto& q : references) refs.push_back(std::vector<double>(q.data(), q.data() + q.size()));
  auto r = motion({{"type", "body"}, {"references", refs}, {"rate_hz", rate_hz}},
                  static_cast<double>(references.size()) / std::max(rate_hz, 1e-3) + 1.0);
  if (!r) return unexpected(r.error());
  try {
    BodyExecution b = parse_body_execution((*r).contains("execution") ? (*r)["execution"] : json(), shape_);
    if (const auto it = r->find("mounts"); it != r->end()) mounts_ = parse_mounts(*it, shape_);
    return b;
  } catch (const ProtocolError& e) {
    return unexpected(abandon("bridge_protocol", std::string("body: ") + e.what()));
  }
}

json RemoteRobot::scene_request(const std::string& type, json extra) {
  if (!welcome_.scene)
    throw std::runtime_error("robot bridge: " + type + ": the server " + welcome_.server +
                             " has no simulated scene");
  extra["type"] = type;
  // Only questions are repeated after a reconnection: a reset, an oracle step or the lines of
  // the simulated human must not happen twice.
  const bool idempotent = type == "task_check" || type == "partner";
  return exchange(std::move(extra), options_.request_timeout_s, idempotent).body;
}

void RemoteRobot::reset_scene(std::uint32_t seed) {
  scene_request("reset", {{"seed", seed}});
  last_stamp_s_.clear();  // the scene's clock starts again
  measure();
}

TaskCheckMessage RemoteRobot::task_check() {
  const json r = scene_request("task_check");
  try {
    return parse_task_check(r.contains("check") ? r["check"] : json());
  } catch (const ProtocolError& e) {
    throw std::runtime_error(std::string("robot bridge: task_check: ") + e.what());
  }
}

std::string RemoteRobot::oracle_reply() {
  const json r = scene_request("oracle");
  try {
    return string_field(r, "reply", "oracle", 1 << 20);
  } catch (const ProtocolError& e) {
    throw std::runtime_error(std::string("robot bridge: oracle: ") + e.what());
  }
}

std::vector<SpokenLine> RemoteRobot::take_messages() {
  const json r = scene_request("messages");
  try {
    return parse_messages(r);
  } catch (const ProtocolError& e) {
    throw std::runtime_error(std::string("robot bridge: messages: ") + e.what());
  }
}

json RemoteRobot::partner_record() {
  const json r = scene_request("partner");
  const auto it = r.find("record");
  return it != r.end() && it->is_object() ? *it : json::object();
}

}  // namespace gptpolicy::robot::bridge
