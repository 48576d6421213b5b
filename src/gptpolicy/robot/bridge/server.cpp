#include "gptpolicy/robot/bridge/server.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <random>
#include <sstream>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::robot::bridge {

using nlohmann::json;

namespace {

std::int64_t steady_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

std::string random_session() {
  std::random_device rd;
  std::ostringstream s;
  s << std::hex << rd() << rd();
  return s.str();
}

void require_range(const char* option, double v, double lo, double hi) {
  if (!std::isfinite(v) || v < lo || v > hi)
    throw std::invalid_argument(std::string(option) + ": must be in [" + std::to_string(lo) + ", " +
                                std::to_string(hi) + "], not " + std::to_string(v));
}

}  // namespace

//! The server's run-time monitor: the profile's checks, then the bridge's feedback and
//! watchdog at the same tick.
class Server::Monitor : public safety::RuntimeMonitor {
 public:
  Monitor(const safety::CollisionModel& model, Server& server, bool interventions)
      : RuntimeMonitor(model), server_(server), interventions_(interventions) {}
  std::optional<safety::Intervention> check(const safety::TickMeasurement& m) override {
    auto iv = RuntimeMonitor::check(m);
    server_.tick(m);
    return interventions_ ? iv : std::nullopt;
  }
  void observe(const safety::TickMeasurement& m) override {
    RuntimeMonitor::observe(m);
    server_.tick(m);
  }

 private:
  Server& server_;
  bool interventions_;
};

void validate(const ServerOptions& o) {
  if (!is_loopback_host(o.listen.host) && o.token.empty())
    throw std::invalid_argument("--listen " + o.listen.host + ":" + std::to_string(o.listen.port) +
                                ": a server reachable from other machines needs a shared token "
                                "(--token-file FILE; never on the command line)");
  require_range("--heartbeat", o.heartbeat_s, 0.01, 60.0);
  require_range("--watchdog", o.watchdog_s, 0.05, 600.0);
  require_range("feedback_period_s", o.feedback_period_s, 0.001, 10.0);
  require_range("feedback_wall_s", o.feedback_wall_s, 0.001, 10.0);
  if (o.heartbeat_s >= o.watchdog_s)
    throw std::invalid_argument("--heartbeat: must be shorter than --watchdog");
}

Server::Server(Robot& robot, ServerOptions options, SceneService* scene)
    : robot_(robot), options_(std::move(options)), scene_(scene), session_id_(random_session()) {
  validate(options_);
  const auto& p = robot_.profile();
  shape_.arms = robot_.arm_names();
  shape_.dof = p.model.dof();
  shape_.cameras = p.cameras;
  if (p.body)
    for (const auto& j : p.body->joints) shape_.body_joints.push_back(j.name);
  model_ = std::make_unique<safety::CollisionModel>(build_collision_model(p, p.safety));
  model_->set_mounts(robot_.arm_mounts());
  monitor_ = std::make_unique<Monitor>(*model_, *this, options_.interventions);
  robot_.set_safety_monitor(monitor_.get());
  listener_ = std::make_unique<Listener>(options_.listen);
}

Server::~Server() { robot_.set_safety_monitor(nullptr); }

void Server::set_scene(SceneService* scene) {
  scene_ = scene;
  model_->set_mounts(robot_.arm_mounts());
  monitor_->reset();
}

std::uint16_t Server::port() const { return listener_->port(); }

std::string Server::url() const {
  Endpoint e = options_.listen;
  e.port = port();
  if (e.host == "0.0.0.0" || e.host == "::") e.host = e.host == "::" ? "::1" : "127.0.0.1";
  return e.to_string();
}

std::ostream& Server::log() const { return options_.log ? *options_.log : std::cerr; }

int Server::serve() {
  const bool loopback = is_loopback_host(options_.listen.host);
  log() << options_.name << ": serving " << robot_.profile().name
        << (scene_ ? " (task " + scene_->info().task + ", seed " + std::to_string(scene_->info().seed) + ")" : "")
        << " on " << url() << "\n"
        << options_.name << ": "
        << (loopback ? "loopback only" : "REACHABLE FROM OTHER MACHINES")
        << (options_.token.empty() ? ", no token"
                                   : ", clients must present the shared token" +
                                         (options_.token_source.empty() ? std::string()
                                                                        : " from " + options_.token_source))
        << "; watchdog " << options_.watchdog_s << " s\n"
        << std::flush;
  int sessions = 0;
  while (!shutdown_.load() && !interrupt::requested()) {
    auto conn = listener_->accept(0.2);
    if (!conn) continue;
    session(std::move(conn));
    ++sessions;
    if (options_.max_sessions > 0 && sessions >= options_.max_sessions) break;
  }
  return sessions;
}

void Server::session(std::unique_ptr<Connection> conn) {
  const std::string peer = conn->peer();
  // Heartbeats keep the watchdog quiet; a stop during a motion is taken at once, on the I/O
  // thread, because the main thread is inside the robot's motion then.
  conn->set_filter([this](const Frame& f) {
    if (f.binary || f.data.size() > 65536) return false;
    std::string type;
    std::int64_t id = 0;
    try {
      const Message m = parse_message(f.data);
      type = m.type;
      id = m.id;
    } catch (const ProtocolError&) {
      // A stop whose id is malformed is still a stop (answered with none): fail safe.
      const auto j = json::parse(f.data, nullptr, false);
      if (j.is_object() && j.contains("type") && j["type"] == "stop") type = "stop";
    }
    if (type == "heartbeat") return true;
    if (type == "stop" && authenticated_.load()) {
      std::lock_guard lock(stop_mu_);
      if (busy_.load()) {
        stop_requested_.store(true);
        stop_reply_id_.store(id);
        return true;
      }
      // Idle: queued, and counted so that a motion dispatched before it is stopped by it.
      ++queued_stops_;
    }
    return false;
  });
  try {
    std::optional<Frame> first = conn->receive(5.0);
    if (!first || first->binary) {
      log() << options_.name << ": " << peer << ": no hello within 5 s; closed\n";
      return;
    }
    Message hello_msg;
    Hello hello;
    try {
      hello_msg = parse_message(first->data);
      if (hello_msg.type != "hello") throw ProtocolError("type: the first message must be hello");
      hello = parse_hello(hello_msg.body);
    } catch (const ProtocolError& e) {
      error(*conn, hello_msg.id, "invalid_request", e.what());
      log() << options_.name << ": " << peer << ": refused: " << e.what() << "\n";
      return;
    }
    if (hello.version != kVersion) {
      error(*conn, hello_msg.id, "version",
            "this server speaks version " + std::to_string(kVersion) + ", not " + std::to_string(hello.version));
      log() << options_.name << ": " << peer << ": refused: version " << hello.version << "\n";
      return;
    }
    if (!options_.token.empty() && !tokens_equal(hello.token, options_.token)) {
      error(*conn, hello_msg.id, "unauthorized",
            hello.token.empty() ? "this server requires the shared token" : "wrong token");
      log() << options_.name << ": " << peer << ": refused: "
            << (hello.token.empty() ? "no token" : "wrong token") << "\n";
      return;
    }
    Welcome w;
    w.server = options_.name;
    w.session = session_id_;
    w.profile = robot_.profile().resolved;
    w.arms = shape_.arms;
    for (const auto& c : shape_.cameras)
      w.cameras.push_back({c, robot_.profile().image_width, robot_.profile().image_height});
    w.mounts = robot_.arm_mounts();
    w.now_s = robot_.now();
    w.heartbeat_s = options_.heartbeat_s;
    w.watchdog_s = options_.watchdog_s;
    if (scene_) w.scene = scene_->info();
    json wj = to_wire(w);
    wj["id"] = hello_msg.id;
    conn->send_text(wj.dump());
    conn->start_heartbeat(options_.heartbeat_s, [] { return std::string(R"({"type":"heartbeat"})"); });
    log() << options_.name << ": " << peer << ": connected (" << (hello.client.empty() ? "client" : hello.client)
          << ")\n" << std::flush;
    {
      // Nothing an earlier session or an unauthenticated peer said stops this one's motions.
      std::lock_guard lock(stop_mu_);
      stop_requested_.store(false);
      stop_reply_id_.store(0);
      queued_stops_ = 0;
      authenticated_.store(true);
    }
    active_ = conn.get();
    bool warned = false;
    // A peer silent this long is gone (its heartbeats stopped): the slot is freed for the next.
    const double idle_limit = std::max(10.0, 5.0 * options_.watchdog_s);
    for (;;) {
      std::optional<Frame> f = conn->receive(0.2);
      if (shutdown_.load() || interrupt::requested()) break;
      if (!f) {
        const double quiet = conn->seconds_since_receive();
        if (quiet > options_.watchdog_s && !warned) {
          log() << options_.name << ": " << peer << ": silent for " << quiet << " s: the robot holds\n";
          warned = true;
        }
        if (quiet > idle_limit) {
          log() << options_.name << ": " << peer << ": silent for " << quiet << " s: session closed\n";
          break;
        }
        continue;
      }
      warned = false;
      if (f->binary) {
        error(*conn, 0, "invalid_request", "message: binary frames are not requests");
        continue;
      }
      Message m;
      try {
        m = parse_message(f->data);
      } catch (const ProtocolError& e) {
        error(*conn, 0, "invalid_request", e.what());
        continue;
      }
      if (!dispatch(*conn, m)) break;
    }
  } catch (const ConnectionClosed& e) {
    log() << options_.name << ": " << peer << ": " << e.what() << "\n";
  }
  active_ = nullptr;
  authenticated_.store(false);
  // Whatever happened to the policy side, the robot holds where it is.
  robot_.stop();
  log() << options_.name << ": " << peer << ": session ended; the robot holds\n" << std::flush;
}

void Server::reply(Connection& conn, std::int64_t id, const char* type, json body) {
  if (id == 0) return;  // requests without an id get no answer (a stop sent while failing)
  body["type"] = type;
  body["id"] = id;
  body["now_s"] = robot_.now();
  body["monitor"] = to_wire(monitor_->counters());
  conn.send_text(body.dump());
}

void Server::error(Connection& conn, std::int64_t id, const std::string& code, const std::string& message) {
  conn.send_text(json{{"type", "error"}, {"id", id}, {"code", code}, {"message", message}}.dump());
}

void Server::tick(const safety::TickMeasurement& m) {
  Connection* conn = active_;
  if (!conn) return;
  const std::int64_t now_ns = steady_ns();
  if (m.time_s - last_feedback_robot_s_ >= options_.feedback_period_s ||
      1e-9 * static_cast<double>(now_ns - last_feedback_wall_ns_) >= options_.feedback_wall_s) {
    last_feedback_robot_s_ = m.time_s;
    last_feedback_wall_ns_ = now_ns;
    if (m.joints.size() == shape_.arms.size()) {
      Feedback fb;
      fb.stamp_s = m.time_s;
      fb.now_s = robot_.now();
      fb.measured = m.joints;
      try {
        conn->send_text(to_wire(fb).dump());
      } catch (const ConnectionClosed&) {
      }
    }
  }
  // An operator's Ctrl+C already set is the operator's: the server neither adds nor clears it.
  if (!busy_.load() || caused_.load() != 0 || interrupt::requested()) return;
  // The motion stops at the robot's next tick through the interrupt it already obeys: a stop
  // taken during it, or one queued after it (the queue is in order: earlier ones were handled).
  bool stop = stop_requested_.load();
  if (!stop) {
    std::lock_guard lock(stop_mu_);
    stop = queued_stops_ > 0;
  }
  if (stop) {
    caused_.store(1);
    interrupt::request();
  } else if (!conn->is_open() || conn->seconds_since_receive() > options_.watchdog_s) {
    silent_s_ = conn->seconds_since_receive();
    caused_.store(2);
    interrupt::request();
  }
}

template <class F>
auto Server::moving(F&& f) -> decltype(f()) {
  {
    std::lock_guard lock(stop_mu_);
    caused_.store(0);
    stop_reply_id_.store(0);
    busy_.store(true);
  }
  last_feedback_robot_s_ = -1e300;
  // Whatever the backend does (a driver that throws), the flags are left clean and a stop the
  // server caused is taken back.
  struct Done {
    Server& s;
    ~Done() {
      std::lock_guard lock(s.stop_mu_);
      s.busy_.store(false);
      if (s.caused_.exchange(0) != 0) interrupt::clear();
      s.stop_requested_.store(false);
    }
  };
  decltype(f()) result = unexpected(Fault{"invalid_command", "not run", ""});
  {
    Done done{*this};
    try {
      result = f();
    } catch (const std::exception& e) {
      robot_.stop();
      result = unexpected(Fault{"tracking_fault", std::string("the robot failed: ") + e.what(), ""});
    }
    const int caused = caused_.load();
    // A stop the server caused (the client's, or the watchdog) is the outcome whatever the
    // backend reported: a gripper move or a hold cut short is not a success.
    if (caused == 2) {
      std::ostringstream m;
      m << "the policy side was silent for " << silent_s_ << " s (watchdog " << options_.watchdog_s
        << " s): the robot stopped and holds";
      result = unexpected(Fault{"watchdog", m.str(), ""});
      log() << options_.name << ": watchdog: " << m.str() << "\n";
      robot_.stop();
    } else if (caused == 1 && result) {
      result = unexpected(Fault{"interrupted", "stopped by the policy side", ""});
      robot_.stop();
    }
  }
  return result;
}

json Server::state_json() {
  State s;
  s.arms = robot_.measure();
  s.body = robot_.measure_body();
  s.mounts = robot_.arm_mounts();
  s.human_in_workspace = robot_.human_in_workspace();
  s.now_s = robot_.now();
  s.stamp_s = s.now_s;  // the oldest of what it carries
  for (const auto& a : s.arms) s.stamp_s = std::min(s.stamp_s, a.stamp_s);
  if (s.body) s.stamp_s = std::min(s.stamp_s, s.body->stamp_s);
  s.monitor = monitor_->counters();
  return to_wire(s);
}

bool Server::dispatch(Connection& conn, const Message& m) {
  const std::string& t = m.type;
  try {
    if (t == "measure") {
      json s = state_json();
      s.erase("type");
      reply(conn, m.id, "result", std::move(s));
    } else if (t == "capture") {
      int quality = 95;
      if (const auto it = m.body.find("jpeg_quality"); it != m.body.end() && !it->is_null()) {
        const double q = number_field(m.body, "jpeg_quality", "capture");
        if (q < 1 || q > 100 || q != std::floor(q)) throw ProtocolError("capture.jpeg_quality: must be an integer in [1, 100]");
        quality = static_cast<int>(q);
      }
      const auto frames = robot_.capture();
      FramesHeader h;
      std::vector<std::vector<std::uint8_t>> jpegs;
      for (const auto& f : frames) {
        jpegs.push_back(perception::encode_jpeg(f.image, quality));
        h.frames.push_back({f.camera, f.image.width, f.image.height, f.capture_s, jpegs.back().size(), f.model});
      }
      h.now_s = robot_.now();
      json body = to_wire(h);
      body.erase("type");
      if (m.id == 0) return true;  // no reply: no images without their header either
      reply(conn, m.id, "result", std::move(body));
      for (const auto& j : jpegs) conn.send_binary(std::string(j.begin(), j.end()));
    } else if (t == "execute") {
      const motion::Plan plan = parse_plan(m.body.contains("plan") ? m.body["plan"] : json(), shape_);
      auto r = moving([&] { return robot_.execute(plan); });
      if (r) reply(conn, m.id, "result", {{"report", to_wire(*r)}});
      else reply(conn, m.id, "fault", {{"fault", to_wire(r.error())}});
    } else if (t == "gripper") {
      const auto openings = parse_openings(m.body, shape_);
      auto r = moving([&] { return robot_.set_gripper(openings); });
      if (r) reply(conn, m.id, "result", {{"report", to_wire(*r)}});
      else reply(conn, m.id, "fault", {{"fault", to_wire(r.error())}});
    } else if (t == "hold") {
      const double s = number_field(m.body, "seconds", "hold");
      if (s < 0.0 || s > 600.0) throw ProtocolError("hold.seconds: must be in [0, 600]");
      auto r = moving([&]() -> Expected<bool, Fault> {
        robot_.hold(s);
        return true;
      });
      if (r) reply(conn, m.id, "result", json::object());
      else reply(conn, m.id, "fault", {{"fault", to_wire(r.error())}});
    } else if (t == "stop") {
      robot_.stop();
      {
        std::lock_guard lock(stop_mu_);
        if (queued_stops_ > 0) --queued_stops_;
      }
      reply(conn, m.id, "result", json::object());
    } else if (t == "body") {
      const BodyRequest b = parse_body_request(m.body, shape_);
      auto r = moving([&] { return robot_.move_body(b.references, b.rate_hz); });
      // The arms' bases moved with the body: the monitor's model follows.
      model_->set_mounts(robot_.arm_mounts());
      json mounts = json::array();
      for (const auto& p : robot_.arm_mounts()) mounts.push_back(geometry::to_xyzquat(p));
      if (r) reply(conn, m.id, "result", {{"execution", to_wire(*r)}, {"mounts", mounts}});
      else reply(conn, m.id, "fault", {{"fault", to_wire(r.error())}});
    } else if (t == "reset" || t == "task_check" || t == "oracle" || t == "messages" || t == "partner") {
      if (!scene_) {
        error(conn, m.id, "no_scene", "\"" + t + "\" needs a simulator server (gptpolicy sim serve)");
        return true;
      }
      if (t == "reset") {
        const double seed = number_field(m.body, "seed", "reset");
        if (seed < 0 || seed > 4294967295.0 || seed != std::floor(seed))
          throw ProtocolError("reset.seed: must be an integer in [0, 4294967295]");
        scene_->reset(static_cast<std::uint32_t>(seed));
        model_->set_mounts(robot_.arm_mounts());
        monitor_->reset();  // the episode's counts start with its scene
        reply(conn, m.id, "result", json::object());
      } else if (t == "task_check") {
        reply(conn, m.id, "result", {{"check", scene_->check()}});
      } else if (t == "oracle") {
        const auto r = scene_->oracle_reply();
        if (!r) {
          error(conn, m.id, "no_oracle", "task " + scene_->info().task + " has no scripted oracle");
          return true;
        }
        reply(conn, m.id, "result", {{"reply", *r}});
      } else if (t == "messages") {
        reply(conn, m.id, "result", {{"messages", scene_->take_messages()}});
      } else {
        reply(conn, m.id, "result", {{"record", scene_->partner_record()}});
      }
    } else if (t == "hello") {
      error(conn, m.id, "invalid_request", "hello: already connected");
    } else {
      error(conn, m.id, "unknown_request", "type: \"" + t + "\" is not a request of this protocol");
    }
    // A stop that came with an id during the motion is answered after it.
    if (const std::int64_t sid = stop_reply_id_.exchange(0); sid != 0)
      reply(conn, sid, "result", json::object());
  } catch (const ProtocolError& e) {
    // Nothing moved: the request is refused as a whole and the session goes on.
    error(conn, m.id, "invalid_request", e.what());
  } catch (const ConnectionClosed&) {
    throw;
  } catch (const std::exception& e) {
    error(conn, m.id, "server_error", e.what());
    log() << options_.name << ": " << t << ": " << e.what() << "\n";
  }
  return true;
}

}  // namespace gptpolicy::robot::bridge
