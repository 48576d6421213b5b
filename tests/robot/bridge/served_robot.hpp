// Test fixtures of the bridge: a real Server around a simulator in a background thread, and a
// scripted server that speaks the wire format but misbehaves on purpose.
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/bridge/connection.hpp"
#include "gptpolicy/robot/bridge/protocol.hpp"
#include "gptpolicy/robot/bridge/server.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::test {

//! Server::serve() on a thread; stopped and joined at the end.
class ServingThread {
 public:
  ServingThread(robot::Robot& robot, robot::bridge::ServerOptions o,
                robot::bridge::SceneService* scene = nullptr) {
    o.listen = robot::bridge::parse_listen_address(o.listen.host + ":0");
    if (!o.log) o.log = &log_;
    server_ = std::make_unique<robot::bridge::Server>(robot, o, nullptr);
    if (scene) server_->set_scene(scene);
    thread_ = std::thread([this] { server_->serve(); });
  }
  ~ServingThread() {
    server_->shutdown();
    thread_.join();
  }
  robot::bridge::Endpoint endpoint() const {
    return robot::bridge::parse_robot_url("ws://127.0.0.1:" + std::to_string(server_->port()));
  }
  robot::bridge::Server& server() { return *server_; }
  std::string log() const { return log_.str(); }

 private:
  std::ostringstream log_;
  std::unique_ptr<robot::bridge::Server> server_;
  std::thread thread_;
};

//! Speaks the protocol from a script: answers hello with a real profile's welcome, then hands
//! every later request to on_request, which may answer, misbehave or close. Records what came.
class ScriptedServer {
 public:
  using Handler = std::function<void(robot::bridge::Connection&, const robot::bridge::Message&)>;
  explicit ScriptedServer(const std::string& profile = "yam")
      : listener_(robot::bridge::parse_listen_address("127.0.0.1:0")),
        profile_(robot::load_robot_profile(profile)) {
    thread_ = std::thread([this] { run(); });
  }
  ~ScriptedServer() {
    stop_.store(true);
    thread_.join();
  }
  void on_request(Handler h) {
    std::lock_guard lock(mu_);
    handler_ = std::move(h);
  }
  //! A new session id on every connection (a restarted server).
  void new_session_each_time() { fresh_sessions_ = true; }
  robot::bridge::Endpoint endpoint() const {
    return robot::bridge::parse_robot_url("ws://127.0.0.1:" + std::to_string(listener_.port()));
  }
  std::vector<std::string> received() {
    std::lock_guard lock(mu_);
    return received_;
  }
  bool received_type(const std::string& type) {
    for (const auto& r : received())
      if (r == type) return true;
    return false;
  }
  int connections() const { return connections_.load(); }
  const robot::RobotProfile& profile() const { return profile_; }

  //! A state message for this profile at robot time t (measured at stamp).
  nlohmann::json state(std::int64_t id, double t, double stamp) const {
    robot::bridge::State s;
    for (const auto& m : profile_.arms) {
      robot::ArmMeasurement a;
      a.arm = m.name;
      a.joint_pos = a.joint_vel = a.joint_torque = profile_.home_joints;
      a.joint_vel.setZero();
      a.joint_torque.setZero();
      a.tcp = profile_.model.fk(profile_.home_joints);
      a.stamp_s = stamp;
      s.arms.push_back(a);
      s.mounts.push_back(m.base_in_world);
    }
    s.stamp_s = stamp;
    s.now_s = t;
    auto j = robot::bridge::to_wire(s);
    j["type"] = "result";
    j["id"] = id;
    return j;
  }
  nlohmann::json feedback(double t, double stamp, int joints = -1) const {
    robot::bridge::Feedback f;
    f.stamp_s = stamp;
    f.now_s = t;
    Eigen::VectorXd q = profile_.home_joints;
    if (joints >= 0) q = Eigen::VectorXd::Zero(joints);
    f.measured = {q, q};
    return robot::bridge::to_wire(f);
  }

 private:
  void run() {
    int n = 0;
    while (!stop_.load()) {
      auto conn = listener_.accept(0.1);
      if (!conn) continue;
      ++connections_;
      conn->set_filter([](const robot::bridge::Frame& f) {
        return !f.binary && f.data.find("\"heartbeat\"") != std::string::npos;
      });
      try {
        while (!stop_.load()) {
          auto f = conn->receive(0.1);
          if (!f) continue;
          const auto m = robot::bridge::parse_message(f->data);
          {
            std::lock_guard lock(mu_);
            received_.push_back(m.type);
          }
          if (m.type == "hello") {
            robot::bridge::Welcome w;
            w.server = "scripted";
            w.session = fresh_sessions_ ? "s" + std::to_string(++n) : "s";
            w.profile = profile_.resolved;
            for (const auto& a : profile_.arms) {
              w.arms.push_back(a.name);
              w.mounts.push_back(a.base_in_world);
            }
            for (const auto& c : profile_.cameras)
              w.cameras.push_back({c, profile_.image_width, profile_.image_height});
            auto j = robot::bridge::to_wire(w);
            j["id"] = m.id;
            conn->send_text(j.dump());
            continue;
          }
          Handler h;
          {
            std::lock_guard lock(mu_);
            h = handler_;
          }
          if (h) h(*conn, m);
          if (!conn->is_open()) break;
        }
      } catch (const std::exception&) {
      }
    }
  }

  robot::bridge::Listener listener_;
  robot::RobotProfile profile_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<int> connections_{0};
  bool fresh_sessions_ = false;
  std::mutex mu_;
  Handler handler_;
  std::vector<std::string> received_;
};

}  // namespace gptpolicy::test
