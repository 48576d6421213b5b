// The serving side of the bridge (docs/bridge.md): wraps any Robot (the simulator, a hardware
// backend) and answers one policy connection at a time. It runs the run-time monitor at the
// robot's control ticks, streams feedback from them, and holds the robot when the policy side
// goes silent (the watchdog), disconnects or asks to stop. Listening off loopback requires a
// shared token.
#pragma once

#include <atomic>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/robot/bridge/connection.hpp"
#include "gptpolicy/robot/bridge/protocol.hpp"
#include "gptpolicy/robot/bridge/scene_service.hpp"
#include "gptpolicy/robot/robot.hpp"
#include "gptpolicy/safety/collision_model.hpp"
#include "gptpolicy/safety/runtime_monitor.hpp"

namespace gptpolicy::robot::bridge {

struct ServerOptions {
  Endpoint listen{"127.0.0.1", kDefaultPort, "/"};
  std::string token;         //!< required off loopback; "" : none
  std::string token_source;  //!< where it was read, for the start-up line
  double heartbeat_s = 0.5;
  double watchdog_s = 2.0;
  double feedback_period_s = 0.1;  //!< robot clock between feedback messages
  double feedback_wall_s = 0.25;   //!< and at most this much wall time
  bool interventions = true;       //!< the monitor may stop motions (off only in tests)
  std::string name = "gptpolicy robot server";
  int max_sessions = 0;  //!< > 0: serve() returns after that many connections ended
  std::ostream* log = nullptr;  //!< nullptr: std::cerr
};

//! Checks the options before anything binds: a non-loopback address without a token, timing
//! values out of range. Throws std::invalid_argument naming the option.
void validate(const ServerOptions& options);

class Server {
 public:
  //! Validates, builds the monitor from the robot's profile and binds the port. The robot and
  //! the scene must outlive the server. Throws std::invalid_argument or std::runtime_error.
  Server(Robot& robot, ServerOptions options, SceneService* scene = nullptr);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  //! The simulator's scene (after its first reset): the monitor's counts start again.
  void set_scene(SceneService* scene);
  std::uint16_t port() const;
  std::string url() const;  //!< ws://HOST:PORT/
  //! Serves connections one after another until interrupt::request() (Ctrl+C), shutdown() or
  //! max_sessions. Returns the number of sessions served.
  int serve();
  //! From any thread: serve() returns at its next look (within 0.2 s).
  void shutdown() { shutdown_.store(true); }

  class Monitor;

 private:
  void session(std::unique_ptr<Connection> conn);
  //! One request; false ends the session.
  bool dispatch(Connection& conn, const Message& m);
  void reply(Connection& conn, std::int64_t id, const char* type, nlohmann::json body);
  void error(Connection& conn, std::int64_t id, const std::string& code, const std::string& message);
  //! Runs a motion with the stop flag armed; maps an interrupt the server caused.
  template <class F>
  auto moving(F&& f) -> decltype(f());
  //! Called by the monitor at every control tick.
  void tick(const safety::TickMeasurement& m);
  nlohmann::json state_json();
  std::ostream& log() const;

  Robot& robot_;
  ServerOptions options_;
  SceneService* scene_;
  RobotShape shape_;
  std::unique_ptr<safety::CollisionModel> model_;
  std::unique_ptr<Monitor> monitor_;
  std::unique_ptr<Listener> listener_;
  std::string session_id_;
  std::atomic<bool> shutdown_{false};
  // The current connection and what its ticks must do (main thread, but for the atomics).
  Connection* active_ = nullptr;
  std::atomic<bool> busy_{false}, stop_requested_{false};
  std::atomic<int> caused_{0};  //!< 0: none, 1: the client's stop, 2: the watchdog
  std::atomic<std::int64_t> stop_reply_id_{0};  //!< a stop with an id taken during a motion
  std::atomic<bool> authenticated_{false};        //!< stops count only from a welcomed client
  std::mutex stop_mu_;  //!< the filter's stop decision against a motion's start and end
  int queued_stops_ = 0;  //!< idle stops queued and not yet handled (under stop_mu_)
  double last_feedback_robot_s_ = -1e300;
  std::int64_t last_feedback_wall_ns_ = 0;
  double silent_s_ = 0.0;
};

}  // namespace gptpolicy::robot::bridge
