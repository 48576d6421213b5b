// The `remote` backend (issue 18): a Robot in another process or on another machine, reached
// through the bridge (docs/bridge.md). Motion requests are sent whole, as the timed joint
// trajectory the planner made and the safety layer checked; the server streams them at the
// robot's rate. While a motion runs the client expects feedback: a server that goes quiet
// (stall), disconnects, sends something malformed or data older than a bound (stale) or reports
// a fault ends the motion with a Fault whose code says which, after a stop was sent.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/robot/bridge/connection.hpp"
#include "gptpolicy/robot/bridge/protocol.hpp"
#include "gptpolicy/robot/robot.hpp"

namespace gptpolicy::robot::bridge {

struct RemoteOptions {
  double connect_timeout_s = 5.0;
  double request_timeout_s = 10.0;  //!< a reply to a request that moves nothing
  //! The longest wait for feedback while a motion, a gripper move or a hold runs.
  double stall_timeout_s = 2.0;
  //! Measurements, frames and feedback older than this on the robot clock are refused.
  double max_age_s = 0.5;
  //! Reconnections per request that may be repeated (measure, capture, queries): it is tried
  //! at most 1 + reconnect_attempts times.
  int reconnect_attempts = 3;
  double reconnect_delay_s = 0.5;
  int jpeg_quality = 95;  //!< asked of the server; the model is sent its own re-encoding
  std::string token;      //!< shared token ("" : none; a non-loopback server requires one)
  std::string client = "gptpolicy";
};

//! What the client counted (for the run record and benchmarks).
struct RemoteStats {
  int reconnects = 0;
  std::int64_t requests = 0, feedback = 0, bytes_in = 0, bytes_out = 0;
  nlohmann::json to_json() const;
};

class RemoteRobot : public Robot {
 public:
  //! Connects, says hello and reads the welcome: the profile (parsed as a profile file would
  //! be), arms, cameras and mounts. Throws std::runtime_error saying what failed (cannot
  //! connect, refused token, another protocol version, a broken profile).
  static std::unique_ptr<RemoteRobot> connect(const Endpoint& endpoint, RemoteOptions options);
  ~RemoteRobot() override;

  const RobotProfile& profile() const override { return profile_; }
  const std::vector<std::string>& arm_names() const override { return shape_.arms; }
  //! The robot clock as of the last message from the server.
  double now() const override { return now_s_; }
  //! Throws std::runtime_error (disconnected after the retries, malformed, stale).
  std::vector<ArmMeasurement> measure() override;
  std::vector<CameraFrame> capture() override;
  Expected<ExecutionReport, Fault> execute(const motion::Plan& plan) override;
  Expected<GripperReport, Fault> set_gripper(
      const std::vector<std::optional<double>>& openings) override;
  //! Throws std::runtime_error when the server does not hold (a hold that cannot be confirmed).
  void hold(double seconds) override;
  //! Best effort: asks the server to stop, reconnecting at most once; never throws.
  void stop() override;
  //! The server runs the run-time monitor itself (behind the Robot interface, where the control
  //! ticks are); its counts come back with every reply (monitor_counters).
  void set_safety_monitor(safety::RuntimeMonitor*) override {}
  bool human_in_workspace() const override;
  std::vector<geometry::Pose> arm_mounts() const override { return mounts_; }
  std::optional<BodyMeasurement> measure_body() override;
  Expected<BodyExecution, Fault> move_body(const std::vector<Eigen::VectorXd>& references,
                                           double rate_hz) override;

  const Welcome& welcome() const { return welcome_; }
  const RobotShape& shape() const { return shape_; }
  //! The server's monitor counts as of its last reply (nullopt before any).
  const std::optional<safety::SafetyCounters>& monitor_counters() const { return monitor_; }
  const RemoteStats& stats() const { return stats_; }

  //! A simulator server's scene (welcome().scene): each throws std::runtime_error when the
  //! server has none or the request fails.
  void reset_scene(std::uint32_t seed);
  TaskCheckMessage task_check();
  std::string oracle_reply();
  std::vector<SpokenLine> take_messages();
  nlohmann::json partner_record();

 private:
  RemoteRobot(Endpoint endpoint, RemoteOptions options);
  //! Connects and reads the welcome; on a reconnection the session must be the same.
  void open();
  //! Opens the connection again when it was dropped (after the delay from the second attempt).
  void reconnect(int attempt);
  //! Sends a request and waits for its result (feedback in between refreshes the wait); an
  //! idempotent request is repeated after reconnecting. Returns the result or fault body.
  Message exchange(nlohmann::json request, double timeout_s, bool idempotent);
  Message exchange_once(const nlohmann::json& request, double timeout_s, std::int64_t id);
  //! A motion: waits for feedback and the result; maps every failure to a Fault.
  Expected<nlohmann::json, Fault> motion(nlohmann::json request, double expected_s);
  void apply_state(const State& s);
  //! Refuses data older than max_age_s, or older than what came before on its stream ("arms",
  //! "camera:<name>").
  void check_fresh(double stamp_s, double now_s, const std::string& what, const std::string& stream);
  void drop(const std::string& why);
  //! Sends a stop (best effort), drops the connection and says why: a motion whose outcome
  //! this side cannot trust.
  Fault abandon(const std::string& code, const std::string& why);
  void send(const nlohmann::json& j);
  nlohmann::json scene_request(const std::string& type, nlohmann::json extra = nlohmann::json::object());

  Endpoint endpoint_;
  RemoteOptions options_;
  std::unique_ptr<Connection> conn_;
  Welcome welcome_;
  RobotProfile profile_;
  RobotShape shape_;
  std::vector<geometry::Pose> mounts_;
  double now_s_ = 0.0;
  std::map<std::string, double> last_stamp_s_;
  std::int64_t next_id_ = 1;
  mutable bool human_ = false;
  std::optional<safety::SafetyCounters> monitor_;
  RemoteStats stats_;
};

}  // namespace gptpolicy::robot::bridge
