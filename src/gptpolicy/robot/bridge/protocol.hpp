// The robot bridge's wire protocol (docs/bridge.md, issue 18): JSON text frames over a WebSocket,
// each {"type", "id", ...}, with camera images as binary frames after their header. Everything
// read from the wire is untrusted: every parser here checks types, sizes, finiteness and the
// robot's shape, and throws ProtocolError "<field>: <problem>" (fuzz_bridge_message).
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/perception/camera.hpp"
#include "gptpolicy/robot/robot.hpp"
#include "gptpolicy/safety/runtime_monitor.hpp"

namespace gptpolicy::robot::bridge {

inline constexpr const char* kProtocolName = "gptpolicy-bridge";
inline constexpr int kVersion = 1;
//! Largest text frame read (a long plan of two 7-joint arms is well under 4 MiB).
inline constexpr std::size_t kMaxTextBytes = 16u << 20;
//! Largest binary frame read (one JPEG).
inline constexpr std::size_t kMaxBinaryBytes = 32u << 20;
//! Bounds on what a well-formed peer sends; more is refused, never allocated.
inline constexpr std::size_t kMaxArms = 8, kMaxJoints = 16, kMaxCameras = 16;
inline constexpr std::size_t kMaxSamples = 200000;
//! Longest motion, start delay or final hold of one plan (s), as the longest hold.
inline constexpr double kMaxPlanSeconds = 600.0;

//! A message that does not follow the protocol; what() names the field.
class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! One text frame: its type, its request id (0 for none: heartbeats) and the whole object.
struct Message {
  std::string type;
  std::int64_t id = 0;
  nlohmann::json body;
};

//! Parses a text frame: a JSON object under kMaxTextBytes with a string "type" and, when there
//! is one, a non-negative integer "id". Throws ProtocolError.
Message parse_message(std::string_view text);

//! The shape the peer's robot has: messages about it are checked against it.
struct RobotShape {
  std::vector<std::string> arms;
  int dof = 0;
  std::vector<std::string> body_joints;  //!< empty without a mobile body
  std::vector<std::string> cameras;
};

//! The client's opening message.
struct Hello {
  int version = kVersion;
  std::string token;   //!< the shared token ("" when none is given)
  std::string client;  //!< who is asking, for the server's log
};
nlohmann::json to_wire(const Hello& h);
Hello parse_hello(const nlohmann::json& j);

//! A simulator server's scene (sim serve): the task, its seed and what it can answer.
struct SceneInfo {
  std::string task;
  std::uint32_t seed = 0;
  bool oracle = false;       //!< the scripted oracle answers "oracle" requests
  bool interactive = false;  //!< a simulated human acts in the scene
};

struct CameraInfo {
  std::string name;
  int width = 0, height = 0;
};

//! The server's answer to hello.
struct Welcome {
  int version = kVersion;
  std::string server;   //!< "gptpolicy sim serve", "gptpolicy hardware yam", ...
  std::string session;  //!< the same across reconnections to one server process
  nlohmann::json profile;  //!< the embodiment profile, resolved (RobotProfile::resolved)
  std::vector<std::string> arms;
  std::vector<CameraInfo> cameras;
  std::vector<geometry::Pose> mounts;
  double now_s = 0.0;
  double heartbeat_s = 0.5;  //!< the server sends a heartbeat at least this often
  double watchdog_s = 2.0;   //!< the server holds the robot after this long without a message
  std::optional<SceneInfo> scene;
};
nlohmann::json to_wire(const Welcome& w);
//! Checks the fields; the profile is only checked to be an object with a string "name" (the
//! caller parses it as a profile).
Welcome parse_welcome(const nlohmann::json& j);

//! The answer to "measure".
struct State {
  std::vector<ArmMeasurement> arms;
  std::optional<BodyMeasurement> body;
  std::vector<geometry::Pose> mounts;
  bool human_in_workspace = false;
  double stamp_s = 0.0;  //!< robot clock of the measurement
  double now_s = 0.0;    //!< robot clock when it was sent
  std::optional<safety::SafetyCounters> monitor;  //!< the server's run-time monitor
};
nlohmann::json to_wire(const State& s);
State parse_state(const nlohmann::json& j, const RobotShape& shape);

//! One camera's header in "frames"; its JPEG is the next binary frame.
struct FrameHeader {
  std::string camera;
  int width = 0, height = 0;
  double capture_s = 0.0;
  std::size_t bytes = 0;
  perception::CameraModel model;
};
struct FramesHeader {
  std::vector<FrameHeader> frames;
  double now_s = 0.0;
};
nlohmann::json to_wire(const FramesHeader& f);
FramesHeader parse_frames(const nlohmann::json& j, const RobotShape& shape);

//! The timed joint trajectory of "execute": what the backend needs of an accepted plan.
nlohmann::json to_wire(const motion::Plan& plan);
//! An accepted plan (the server's backend checks it again: limits, steps, playback cap).
motion::Plan parse_plan(const nlohmann::json& j, const RobotShape& shape);

//! Progress during "execute", "body", "gripper" and "hold": the robot clock and the measured
//! joints per arm slot (what the backend's control tick saw).
struct Feedback {
  double stamp_s = 0.0, now_s = 0.0;
  std::vector<Eigen::VectorXd> measured;
};
nlohmann::json to_wire(const Feedback& f);
Feedback parse_feedback(const nlohmann::json& j, const RobotShape& shape);

nlohmann::json to_wire(const ExecutionReport& r);
ExecutionReport parse_execution(const nlohmann::json& j, const RobotShape& shape);
nlohmann::json to_wire(const GripperReport& r);
GripperReport parse_gripper(const nlohmann::json& j, const RobotShape& shape);
nlohmann::json to_wire(const BodyExecution& b);
BodyExecution parse_body_execution(const nlohmann::json& j, const RobotShape& shape);
nlohmann::json to_wire(const Fault& f);
Fault parse_fault(const nlohmann::json& j);
nlohmann::json to_wire(const safety::SafetyCounters& c);
safety::SafetyCounters parse_counters(const nlohmann::json& j);

//! The arms' bases in the world, one per arm slot (a mobile body's "mounts").
std::vector<geometry::Pose> parse_mounts(const nlohmann::json& j, const RobotShape& shape);

//! A gripper request: per arm slot a normalized opening in [0, 1], or null to keep it.
std::vector<std::optional<double>> parse_openings(const nlohmann::json& j, const RobotShape& shape);
//! A body request: references (body joint order) and their rate.
struct BodyRequest {
  std::vector<Eigen::VectorXd> references;
  double rate_hz = 0.0;
};
BodyRequest parse_body_request(const nlohmann::json& j, const RobotShape& shape);

//! A simulator's task check ("task_check").
struct TaskCheckMessage {
  bool has_criterion = false, success = false;
  double progress = 0.0;
  nlohmann::json details = nlohmann::json::object();
};
TaskCheckMessage parse_task_check(const nlohmann::json& j);

//! The simulated human's lines since the last "messages" request.
struct SpokenLine {
  double t_s = 0.0;
  std::string text;
};
std::vector<SpokenLine> parse_messages(const nlohmann::json& j);

//! Typed field reads of a wire object: throw ProtocolError naming the field.
double number_field(const nlohmann::json& obj, const char* key, const std::string& where);
std::string string_field(const nlohmann::json& obj, const char* key, const std::string& where,
                         std::size_t max_length = 4096);
bool bool_field(const nlohmann::json& obj, const char* key, const std::string& where);

}  // namespace gptpolicy::robot::bridge
