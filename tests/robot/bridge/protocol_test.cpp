// The wire protocol's codecs: what is sent comes back equal, and every malformed shape is
// refused with the field named (the same rule as the model replies' parsers).
#include "gptpolicy/robot/bridge/protocol.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace gptpolicy::robot::bridge {
namespace {

using nlohmann::json;

RobotShape two_arms() {
  RobotShape s;
  s.arms = {"left", "right"};
  s.dof = 6;
  s.cameras = {"top", "left_wrist", "right_wrist"};
  return s;
}

Eigen::VectorXd q6(double base) {
  Eigen::VectorXd q(6);
  for (int i = 0; i < 6; ++i) q[i] = base + 0.1 * i + 1e-13;  // not short in decimal
  return q;
}

// Expects parse to throw ProtocolError whose text contains field.
template <class F>
void expect_refused(F&& parse, const std::string& field) {
  try {
    parse();
    ADD_FAILURE() << "accepted; expected a refusal naming " << field;
  } catch (const ProtocolError& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

motion::Plan plan_of(int samples) {
  motion::Plan p;
  p.accepted = true;
  p.duration_s = 0.1 * (samples - 1);
  p.start_delay_s = 0.05;
  p.final_hold_s = 0.3;
  motion::ArmPlan l, r;
  l.arm = "left";
  r.arm = "right";
  r.moves = true;
  for (int k = 0; k < samples; ++k) {
    r.times.push_back(0.1 * k);
    r.joints.push_back(q6(0.01 * k));
  }
  p.arms = {l, r};
  return p;
}

TEST(BridgeProtocol, MessagesNeedAnObjectWithATypeAndAnIntegerId) {
  EXPECT_EQ(parse_message(R"({"type":"measure","id":7})").id, 7);
  EXPECT_EQ(parse_message(R"({"type":"heartbeat"})").id, 0);
  expect_refused([] { parse_message("not json"); }, "is not JSON");
  expect_refused([] { parse_message("[1,2]"); }, "must be an object");
  expect_refused([] { parse_message(R"({"id":1})"); }, "type");
  expect_refused([] { parse_message(R"({"type":3})"); }, "type");
  expect_refused([] { parse_message(R"({"type":"x","id":-1})"); }, "id");
  expect_refused([] { parse_message(R"({"type":"x","id":1.5})"); }, "id");
  expect_refused([] { parse_message(R"({"type":"x","id":"1"})"); }, "id");
  // A null id is the same as none (JSON peers may send it).
  EXPECT_EQ(parse_message(R"({"type":"x","id":null})").id, 0);
  expect_refused([] { parse_message(std::string(kMaxTextBytes + 1, ' ')); }, "larger than");
}

TEST(BridgeProtocol, PlansRoundTripExactlyAndBadTrajectoriesAreRefused) {
  const auto shape = two_arms();
  const motion::Plan p = plan_of(40);
  const motion::Plan back = parse_plan(json::parse(to_wire(p).dump()), shape);
  ASSERT_EQ(back.arms.size(), 2u);
  EXPECT_FALSE(back.arms[0].moves);
  ASSERT_EQ(back.arms[1].joints.size(), 40u);
  for (size_t k = 0; k < 40; ++k) {
    EXPECT_EQ(back.arms[1].times[k], p.arms[1].times[k]);
    EXPECT_TRUE(back.arms[1].joints[k] == p.arms[1].joints[k]) << "bit-exact through JSON";
  }
  EXPECT_EQ(back.final_hold_s, p.final_hold_s);
  EXPECT_EQ(back.start_delay_s, p.start_delay_s);

  const json good = to_wire(p);
  auto with = [&](const std::function<void(json&)>& edit) {
    json j = good;
    edit(j);
    return j;
  };
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["times"][5] = 0.0; }), shape); },
                 "plan.arms[1].times[5]");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["times"][0] = 0.1; }), shape); },
                 "times[0]");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["joints"][3] = {1, 2}; }), shape); },
                 "plan.arms[1].joints[3]");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["joints"][3][2] = nullptr; }), shape); },
                 "plan.arms[1].joints[3][2]");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["arm"] = "left"; }), shape); },
                 "plan.arms[1].arm");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"].erase(1); }), shape); }, "plan.arms");
  expect_refused([&] { parse_plan(with([](json& j) { j["duration_s"] = 0.5; }), shape); },
                 "end after duration_s");
  expect_refused([&] { parse_plan(with([](json& j) { j["final_hold_s"] = -1; }), shape); }, "negative");
  expect_refused([&] { parse_plan(with([](json& j) { j["final_hold_s"] = 1e7; }), shape); }, "at most");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][0]["times"] = {0.0, 0.1}; }), shape); },
                 "no samples");
  expect_refused([&] { parse_plan(with([](json& j) { j["arms"][1]["times"] = "0"; }), shape); },
                 "must be an array");
  // More samples than any plan has are refused before they are read.
  json big = good;
  big["arms"][1]["times"] = json::array();
  for (std::size_t k = 0; k <= kMaxSamples; ++k) big["arms"][1]["times"].push_back(0);
  expect_refused([&] { parse_plan(big, shape); }, "more than");
}

TEST(BridgeProtocol, StateRoundTripsAndNamesWhatIsMissing) {
  const auto shape = two_arms();
  State s;
  for (const char* arm : {"left", "right"}) {
    ArmMeasurement a;
    a.arm = arm;
    a.joint_pos = q6(0.3);
    a.joint_vel = q6(-0.1);
    a.joint_torque = q6(2.0);
    a.tcp = *geometry::pose_from_xyzquat(std::array<double, 7>{0.3, 0.1, 0.2, 0, 1, 0, 0});
    a.gripper_normalized = 0.7;
    a.gripper_contact = true;
    a.stamp_s = 12.5;
    s.arms.push_back(a);
  }
  s.mounts = {geometry::Pose::identity(), geometry::Pose::identity()};
  s.stamp_s = 12.5;
  s.now_s = 12.5;
  safety::SafetyCounters c;
  c.near_misses = 2;
  c.min_separation_m = 0.04;
  s.monitor = c;
  const State back = parse_state(json::parse(to_wire(s).dump()), shape);
  ASSERT_EQ(back.arms.size(), 2u);
  EXPECT_TRUE(back.arms[1].joint_pos == s.arms[1].joint_pos);
  EXPECT_EQ(back.arms[1].tcp.position, s.arms[1].tcp.position);
  EXPECT_TRUE(back.arms[0].gripper_contact);
  ASSERT_TRUE(back.monitor);
  EXPECT_EQ(back.monitor->near_misses, 2);
  EXPECT_DOUBLE_EQ(back.monitor->min_separation_m, 0.04);
  EXPECT_FALSE(back.body);

  json j = to_wire(s);
  j["arms"][0].erase("joint_vel");
  expect_refused([&] { parse_state(j, shape); }, "state.arms[0].joint_vel");
  j = to_wire(s);
  j["arms"][1]["tcp"] = {0, 0, 0, 0, 0, 0, 0};
  expect_refused([&] { parse_state(j, shape); }, "state.arms[1].tcp");
  j = to_wire(s);
  j["human_in_workspace"] = "no";
  expect_refused([&] { parse_state(j, shape); }, "state.human_in_workspace");
  j = to_wire(s);
  j["body"] = {{"position", {0, 0, 0}}, {"velocity", {0, 0, 0}}, {"stamp_s", 0}};
  expect_refused([&] { parse_state(j, shape); }, "no mobile body");
  // A mobile robot's state must carry its body.
  RobotShape mobile = shape;
  mobile.body_joints = {"base_x", "base_y", "base_yaw"};
  expect_refused([&] { parse_state(to_wire(s), mobile); }, "state.body");
}

TEST(BridgeProtocol, ReportsRoundTripAndFaultCodesAreChecked) {
  const auto shape = two_arms();
  ExecutionReport r;
  r.started_s = 1.0;
  r.finished_s = 3.25;
  for (const char* arm : {"left", "right"}) {
    ArmExecution e;
    e.arm = arm;
    e.moved = std::string(arm) == "right";
    e.requested_joints = e.submitted_joints = q6(0.2);
    e.measured_joints = q6(0.2001);
    e.settle.settled = true;
    e.settle.method = motion::SettleMethod::speed;
    e.settle.samples = 12;
    r.arms.push_back(e);
  }
  r.safety_stop = safety::Intervention{"separation", "left_link6", "right_link6", 0.004, 2.0};
  const ExecutionReport back = parse_execution(json::parse(to_wire(r).dump()), shape);
  EXPECT_EQ(back.to_json(), r.to_json()) << "the record's form is the same on both sides";
  ASSERT_TRUE(back.safety_stop);
  EXPECT_EQ(back.safety_stop->to_json(), r.safety_stop->to_json());

  json j = to_wire(r);
  j["arms"][1]["settle"]["method"] = "guess";
  expect_refused([&] { parse_execution(j, shape); }, "report.arms[1].settle.method");

  EXPECT_EQ(parse_fault({{"code", "tracking_fault"}, {"message", "m"}, {"arm", "left"}}).arm, "left");
  expect_refused([] { parse_fault({{"code", "Bad Code"}, {"message", "m"}}); }, "fault.code");
  expect_refused([] { parse_fault({{"message", "m"}}); }, "fault.code");

  GripperReport g;
  g.arms = {{"left", std::nullopt, 1.0, 0.98, 0.0, 0.1, false}, {"right", 0.0, 0.0, 0.2, -0.2, 5.0, true}};
  EXPECT_EQ(parse_gripper(json::parse(to_wire(g).dump()), shape).to_json(), g.to_json());
  expect_refused([&] { parse_openings({{"openings", {0.5, 1.5}}}, shape); }, "gripper.openings[1]");
  expect_refused([&] { parse_openings({{"openings", {0.5}}}, shape); }, "one entry per arm");
  const auto o = parse_openings({{"openings", {nullptr, 0.25}}}, shape);
  EXPECT_FALSE(o[0]);
  EXPECT_EQ(*o[1], 0.25);
}

TEST(BridgeProtocol, FramesCarryTheirCameraModelAndTheHeaderIsChecked) {
  const auto shape = two_arms();
  FramesHeader h;
  for (const auto& c : shape.cameras) {
    FrameHeader f;
    f.camera = c;
    f.width = 640;
    f.height = 480;
    f.capture_s = 3.0;
    f.bytes = 12345;
    f.model = perception::pinhole_from_fovy(640, 480, 0.9);
    f.model.name = c;
    f.model.distortion.k1 = -0.28;
    f.model.world_from_camera.position = {0.1, 0.2, 0.9};
    h.frames.push_back(f);
  }
  h.now_s = 3.0;
  const FramesHeader back = parse_frames(json::parse(to_wire(h).dump()), shape);
  ASSERT_EQ(back.frames.size(), 3u);
  EXPECT_EQ(back.frames[2].model.to_json(), h.frames[2].model.to_json());
  json j = to_wire(h);
  j["frames"][1]["camera"] = "top";
  expect_refused([&] { parse_frames(j, shape); }, "frames.frames[1].camera");
  j = to_wire(h);
  j["frames"][0]["model"]["K"][0] = -1;
  expect_refused([&] { parse_frames(j, shape); }, "fx and fy");
  j = to_wire(h);
  j["frames"][0]["bytes"] = 0;
  expect_refused([&] { parse_frames(j, shape); }, "frames.frames[0].bytes");
  j = to_wire(h);
  j["frames"][0]["model"]["width"] = 320;
  expect_refused([&] { parse_frames(j, shape); }, "the image's");
  j = to_wire(h);
  j["frames"][0]["encoding"] = "png";
  expect_refused([&] { parse_frames(j, shape); }, "encoding");
}

TEST(BridgeProtocol, WelcomeAndHelloAreCheckedForProtocolAndVersion) {
  Welcome w;
  w.server = "test";
  w.session = "abc";
  w.profile = {{"name", "yam"}};
  w.arms = {"left", "right"};
  w.cameras = {{"top", 640, 480}};
  w.mounts = {geometry::Pose::identity(), geometry::Pose::identity()};
  w.scene = SceneInfo{"arrange_t_shape", 4, true, false};
  const Welcome back = parse_welcome(json::parse(to_wire(w).dump()));
  ASSERT_TRUE(back.scene);
  EXPECT_EQ(back.scene->seed, 4u);
  EXPECT_EQ(back.cameras[0].width, 640);
  json j = to_wire(w);
  j["version"] = 2;
  expect_refused([&] { parse_welcome(j); }, "welcome.version");
  j = to_wire(w);
  j["protocol"] = "other";
  expect_refused([&] { parse_welcome(j); }, "welcome.protocol");
  j = to_wire(w);
  j["mounts"].erase(0);
  expect_refused([&] { parse_welcome(j); }, "welcome.mounts");
  j = to_wire(w);
  j["watchdog_s"] = 0;
  expect_refused([&] { parse_welcome(j); }, "welcome.watchdog_s");

  Hello h;
  h.token = "secret-token-0123456789";
  EXPECT_EQ(parse_hello(to_wire(h)).token, h.token);
  expect_refused([] { parse_hello({{"protocol", "x"}, {"version", 1}}); }, "hello.protocol");
  expect_refused([] { parse_hello({{"protocol", kProtocolName}, {"version", 1}, {"token", 5}}); },
                 "hello.token");
}

TEST(BridgeProtocol, FeedbackAndBodyRequestsAreShapeChecked) {
  auto shape = two_arms();
  Feedback f;
  f.stamp_s = 1.0;
  f.now_s = 1.01;
  f.measured = {q6(0), q6(1)};
  EXPECT_TRUE(parse_feedback(json::parse(to_wire(f).dump()), shape).measured[1] == q6(1));
  json j = to_wire(f);
  j["measured"][0] = {1, 2, 3};
  expect_refused([&] { parse_feedback(j, shape); }, "feedback.measured[0]");
  expect_refused([&] { parse_body_request({{"references", {{0, 0, 0}}}, {"rate_hz", 50}}, shape); },
                 "no mobile body");
  shape.body_joints = {"base_x", "base_y", "base_yaw"};
  EXPECT_EQ(parse_body_request({{"references", {{0, 0, 0}, {0.01, 0, 0}}}, {"rate_hz", 50}}, shape)
                .references.size(),
            2u);
  expect_refused([&] { parse_body_request({{"references", {{0, 0}}}, {"rate_hz", 50}}, shape); },
                 "body.references[0]");
  expect_refused([&] { parse_body_request({{"references", {{0, 0, 0}}}, {"rate_hz", 0}}, shape); },
                 "body.rate_hz");
  expect_refused([&] { parse_task_check({{"has_criterion", true}, {"success", true}, {"progress", 2}}); },
                 "check.progress");
}

}  // namespace
}  // namespace gptpolicy::robot::bridge
