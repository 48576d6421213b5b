// The remote backend against a real server on loopback (a simulator behind it) and against a
// scripted server that stalls, disconnects, sends malformed or stale messages, or faults.
#include "support/arm_plans.hpp"
#include "gptpolicy/robot/bridge/remote_robot.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>
#include <sstream>

#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/motion/body_plan.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/stream_check.hpp"
#include "robot/bridge/served_robot.hpp"
#include "support/arm_plans.hpp"

namespace gptpolicy::robot::bridge {
namespace {

using nlohmann::json;

const std::vector<std::string> kArms = {"left", "right"};

using test::down;
using test::plan_right;

// The right arm's first joint 0.2 rad further over duration_s, a half cosine, no start delay.
motion::Plan slow_plan(Robot& robot, double duration_s) {
  return test::hand_made_plan(robot, test::half_cosine(duration_s), duration_s, 0.0, 0.1);
}

struct InterruptGuard {
  ~InterruptGuard() { interrupt::clear(); }
};

// A bare client that said hello and sent a motion: no heartbeat, no stop unless the test sends it.
std::unique_ptr<Connection> sent_motion(const Endpoint& server, const motion::Plan& plan) {
  auto conn = Connection::connect(server, 2.0);
  conn->send_text(to_wire(Hello{}).dump());
  if (!conn->receive(2.0)) throw std::runtime_error("no welcome");
  conn->send_text(json{{"type", "execute"}, {"id", 5}, {"plan", to_wire(plan)}}.dump());
  return conn;
}

// Forwards to a simulator and keeps the last plan it was given (what crossed the wire).
class PlanKeeper : public Robot {
 public:
  explicit PlanKeeper(sim::SimRobot& sim) : sim_(sim) {}
  const RobotProfile& profile() const override { return sim_.profile(); }
  const std::vector<std::string>& arm_names() const override { return sim_.arm_names(); }
  double now() const override { return sim_.now(); }
  std::vector<ArmMeasurement> measure() override { return sim_.measure(); }
  std::vector<CameraFrame> capture() override { return sim_.capture(); }
  Expected<ExecutionReport, Fault> execute(const motion::Plan& plan) override {
    last_plan = plan;
    if (stall_s > 0.0) {
      // A backend whose control loop hangs: no tick, no feedback.
      std::this_thread::sleep_for(std::chrono::duration<double>(stall_s));
      stall_s = 0.0;
    }
    if (fault) return unexpected(Fault{"tracking_fault", "joint 3 of right lags 0.2 rad", "right"});
    return sim_.execute(plan);
  }
  Expected<GripperReport, Fault> set_gripper(const std::vector<std::optional<double>>& o) override {
    return sim_.set_gripper(o);
  }
  void hold(double s) override { sim_.hold(s); }
  void stop() override { sim_.stop(); }
  void set_safety_monitor(safety::RuntimeMonitor* m) override { sim_.set_safety_monitor(m); }
  std::optional<motion::Plan> last_plan;
  double stall_s = 0.0;
  bool fault = false;

 private:
  sim::SimRobot& sim_;
};

RemoteOptions quick() {
  RemoteOptions o;
  o.stall_timeout_s = 0.4;
  o.request_timeout_s = 2.0;
  o.reconnect_delay_s = 0.05;
  return o;
}

TEST(RemoteRobot, ArmsMoveAsInProcessAndThePlanCrossesTheWireBitForBit) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot local(profile, "", {.cameras = false});
  sim::SimRobot served(profile, "", {.cameras = false});
  PlanKeeper keeper(served);
  test::ServingThread serving(keeper, {});
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  EXPECT_EQ(remote->profile().name, "yam");
  EXPECT_EQ(remote->arm_names(), kArms);
  ASSERT_TRUE(remote->measure()[1].joint_pos == local.measure()[1].joint_pos);

  const motion::Plan plan = plan_right(*remote, {down(0.3, 0.0, 0.15), down(0.28, 0.05, 0.1)});
  ASSERT_TRUE(plan.accepted);
  const auto r = remote->execute(plan);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(keeper.last_plan);
  const auto& got = keeper.last_plan->arms[1];
  ASSERT_EQ(got.times, plan.arms[1].times);
  for (size_t k = 0; k < got.joints.size(); ++k) ASSERT_TRUE(got.joints[k] == plan.arms[1].joints[k]);
  // What the backend streams from it at the profile's rate: every tick, no gap, within limits.
  const double tick = 1.0 / profile.motion.sampling.rate_hz;
  const double end = plan.duration_s + plan.final_hold_s;
  const auto stream = sim::reference_stream(got, tick, end);
  ASSERT_GE(stream.size(), 2u);
  EXPECT_GE((stream.size() - 1) * tick, end - 1e-9) << "the stream reaches the end";
  EXPECT_LT((stream.size() - 2) * tick, end) << "and stops there";
  const auto v = sim::check_stream(stream, tick, profile.motion.joint_limits, {}, got.times);
  EXPECT_FALSE(v) << v->message();

  const auto l = local.execute(plan);
  ASSERT_TRUE(l);
  EXPECT_EQ(r->to_json(), l->to_json()) << "the same report as in-process";
  EXPECT_TRUE(remote->measure()[1].joint_pos == local.measure()[1].joint_pos);
  EXPECT_DOUBLE_EQ(remote->now(), local.now());
  EXPECT_GT(remote->stats().feedback, 0) << "the motion reported progress";

  const auto g = remote->set_gripper({std::nullopt, 0.2});
  const auto lg = local.set_gripper({std::nullopt, 0.2});
  ASSERT_TRUE(g && lg);
  EXPECT_EQ(g->to_json(), lg->to_json());
  remote->hold(0.5);
  local.hold(0.5);
  EXPECT_DOUBLE_EQ(remote->now(), local.now());
  ASSERT_TRUE(remote->monitor_counters());
}

TEST(RemoteRobot, AMobileBodyMovesAndItsMountsFollowAsInProcess) {
  const auto profile = load_robot_profile("kino_lowres");
  sim::SimRobot local(profile, "", {.cameras = false});
  sim::SimRobot served(profile, "", {.cameras = false});
  test::ServingThread serving(served, {});
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  ASSERT_TRUE(remote->profile().body);
  const auto b0 = remote->measure_body();
  ASSERT_TRUE(b0);
  EXPECT_TRUE(b0->position == local.measure_body()->position);
  Eigen::VectorXd target = b0->position;
  target[0] += 0.3;  // base_x
  target[2] += 0.4;  // base_yaw
  const auto& body = *profile.body;
  Eigen::VectorXd speeds(static_cast<Eigen::Index>(body.joints.size()));
  for (size_t j = 0; j < body.joints.size(); ++j) speeds[static_cast<Eigen::Index>(j)] = body.joints[j].speed;
  const auto plan = motion::plan_body_motion(b0->position, target, speeds, body.rate_hz);
  const auto r = remote->move_body(plan.samples, body.rate_hz);
  const auto l = local.move_body(plan.samples, body.rate_hz);
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(l);
  EXPECT_EQ(r->to_json(), l->to_json());
  const auto rm = remote->arm_mounts(), lm = local.arm_mounts();
  ASSERT_EQ(rm.size(), lm.size());
  for (size_t i = 0; i < rm.size(); ++i) EXPECT_EQ(rm[i].position, lm[i].position) << "mounts moved with the base";
  EXPECT_GT((rm[0].position - profile.arms[0].base_in_world.position).norm(), 0.1);
  // A reference outside the body's ranges is refused by the backend and nothing moves.
  auto far = plan.samples;
  far.back()[3] = 40.0;
  const auto bad = remote->move_body(far, body.rate_hz);
  ASSERT_FALSE(bad);
  EXPECT_TRUE(remote->measure_body()->position.isApprox(local.measure_body()->position, 1e-9));
}

TEST(RemoteRobot, FramesArriveAsJpegWithTheirCameraModels) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "");
  test::ServingThread serving(served, {});
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  const auto frames = remote->capture();
  const auto truth = served.capture();
  ASSERT_EQ(frames.size(), truth.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].camera, truth[i].camera);
    EXPECT_EQ(frames[i].model.to_json(), truth[i].model.to_json());
    EXPECT_EQ(frames[i].image.width, truth[i].image.width);
    // JPEG at quality 95: close to the rendered pixels, not equal.
    EXPECT_LT(perception::mean_abs_difference(frames[i].image, truth[i].image), 3.0);
    EXPECT_GT(frames[i].image.contrast(), 5.0);
  }
}

TEST(RemoteRobot, WatchdogStopsTheMotionWhenThePolicySideGoesSilent) {
  InterruptGuard guard;
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  ServerOptions o;
  o.watchdog_s = 0.3;
  o.heartbeat_s = 0.1;
  test::ServingThread serving(served, o);
  const double start = served.measure()[1].joint_pos[0];
  const motion::Plan plan = slow_plan(served, 50.0);
  // A client that sends the motion and then nothing: no heartbeat, no stop.
  auto conn = sent_motion(serving.endpoint(), plan);
  std::optional<Message> result;
  for (int i = 0; i < 200 && !result; ++i) {
    auto f = conn->receive(0.1);
    if (!f) continue;
    auto m = parse_message(f->data);
    if (m.type != "feedback" && m.type != "heartbeat") result = m;
  }
  ASSERT_TRUE(result);
  EXPECT_EQ(result->type, "fault");
  EXPECT_EQ(result->body["fault"]["code"], "watchdog") << result->body.dump();
  EXPECT_NE(serving.log().find("watchdog"), std::string::npos);
  conn.reset();
  // The robot stopped part way and holds there.
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  const double stopped = remote->measure()[1].joint_pos[0];
  EXPECT_LT(stopped - start, 0.15) << "it did not finish the 0.2 rad";
  remote->hold(1.0);
  EXPECT_NEAR(remote->measure()[1].joint_pos[0], stopped, 2e-3);
  EXPECT_FALSE(interrupt::requested()) << "the server's own stop is cleared";
}

TEST(RemoteRobot, AStopSentRightAfterAMotionStopsItEvenBeforeItStarted) {
  InterruptGuard guard;
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  test::ServingThread serving(served, {});
  const double start = served.measure()[1].joint_pos[0];
  const motion::Plan plan = slow_plan(served, 50.0);
  // Back to back: the stop may arrive while the server still reads the plan.
  auto conn = sent_motion(serving.endpoint(), plan);
  conn->send_text(json{{"type", "stop"}, {"id", 6}}.dump());
  std::map<std::int64_t, Message> replies;
  for (int i = 0; i < 100 && replies.size() < 2; ++i) {
    auto f = conn->receive(0.1);
    if (!f) continue;
    auto m = parse_message(f->data);
    if (m.id != 0) replies[m.id] = m;
  }
  ASSERT_EQ(replies.size(), 2u);
  EXPECT_EQ(replies[5].type, "fault");
  EXPECT_EQ(replies[5].body["fault"]["code"], "interrupted") << replies[5].body.dump();
  EXPECT_EQ(replies[6].type, "result");
  conn.reset();
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  EXPECT_LT(std::abs(remote->measure()[1].joint_pos[0] - start), 0.01) << "it hardly moved";
}

TEST(RemoteRobot, APolicySideThatDisconnectsMidMotionLeavesTheRobotHolding) {
  InterruptGuard guard;
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  test::ServingThread serving(served, {});
  const double start = served.measure()[1].joint_pos[0];
  const motion::Plan plan = slow_plan(served, 50.0);
  {
    auto conn = sent_motion(serving.endpoint(), plan);
    ASSERT_TRUE(conn->receive(2.0));  // the first feedback: it moves
  }  // gone
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  const double stopped = remote->measure()[1].joint_pos[0];
  EXPECT_LT(stopped - start, 0.15);
  remote->hold(1.0);
  EXPECT_NEAR(remote->measure()[1].joint_pos[0], stopped, 2e-3);
}

TEST(RemoteRobot, AStalledBackendEndsTheMotionAsBridgeStall) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  PlanKeeper keeper(served);
  test::ServingThread serving(keeper, {});
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  keeper.stall_s = 1.5;
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = remote->execute(slow_plan(*remote, 1.0));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "bridge_stall");
  EXPECT_NE(r.error().message.find("no feedback"), std::string::npos) << r.error().message;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.4);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  // The next request reconnects to the same server.
  EXPECT_NO_THROW(remote->measure());
  EXPECT_EQ(remote->stats().reconnects, 1);
}

TEST(RemoteRobot, ABackendFaultComesBackWithItsCodeAndArm) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  PlanKeeper keeper(served);
  test::ServingThread serving(keeper, {});
  auto remote = RemoteRobot::connect(serving.endpoint(), quick());
  keeper.fault = true;
  const auto r = remote->execute(slow_plan(*remote, 1.0));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "tracking_fault");
  EXPECT_EQ(r.error().arm, "right");
  EXPECT_NE(r.error().message.find("lags"), std::string::npos);
}

TEST(RemoteRobot, TheServerRefusesAMalformedPlanAndNothingMoves) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  test::ServingThread serving(served, {});
  const auto before = served.measure()[1].joint_pos;
  auto conn = Connection::connect(serving.endpoint(), 2.0);
  conn->send_text(to_wire(Hello{}).dump());
  ASSERT_TRUE(conn->receive(2.0));
  json plan = to_wire(slow_plan(served, 1.0));
  plan["arms"][1]["joints"][10][2] = 1e308 * 10;  // inf dumps as null
  conn->send_text(json{{"type", "execute"}, {"id", 9}, {"plan", plan}}.dump());
  auto f = conn->receive(2.0);
  ASSERT_TRUE(f);
  const auto m = parse_message(f->data);
  EXPECT_EQ(m.type, "error");
  EXPECT_EQ(m.id, 9);
  EXPECT_EQ(m.body["code"], "invalid_request");
  EXPECT_NE(m.body["message"].get<std::string>().find("plan.arms[1].joints[10][2]"), std::string::npos);
  // Beyond the joint limits: the backend's own check refuses it.
  json far = to_wire(slow_plan(served, 1.0));
  for (auto& q : far["arms"][1]["joints"]) q[0] = q[0].get<double>() + 50.0 * 0;
  far["arms"][1]["joints"].back()[0] = 40.0;
  conn->send_text(json{{"type", "execute"}, {"id", 10}, {"plan", far}}.dump());
  std::optional<Message> reply;
  while (!reply) {
    auto g = conn->receive(2.0);
    ASSERT_TRUE(g);
    auto mm = parse_message(g->data);
    if (mm.type != "feedback") reply = mm;
  }
  EXPECT_EQ(reply->type, "fault");
  EXPECT_EQ(reply->body["fault"]["code"], "invalid_trajectory");
  conn->send_text(json{{"type", "teleport"}, {"id", 11}}.dump());
  auto u = conn->receive(2.0);
  ASSERT_TRUE(u);
  EXPECT_EQ(parse_message(u->data).body["code"], "unknown_request");
  EXPECT_TRUE(served.measure()[1].joint_pos == before);
}

// ---- a scripted server: the client's side of every failure ----

TEST(RemoteRobot, MalformedStaleAndLostFeedbackEndTheMotionWithAStop) {
  struct Case {
    std::string name, code;
    std::function<void(test::ScriptedServer&, Connection&, const Message&)> act;
  };
  const std::vector<Case> cases = {
      {"stall", "bridge_stall",
       [](test::ScriptedServer& s, Connection& c, const Message&) {
         c.send_text(s.feedback(1.0, 1.0).dump());  // then nothing
       }},
      {"disconnect", "bridge_disconnected",
       [](test::ScriptedServer& s, Connection& c, const Message&) {
         c.send_text(s.feedback(1.0, 1.0).dump());
         c.close();
       }},
      {"wrong joint count", "bridge_protocol",
       [](test::ScriptedServer& s, Connection& c, const Message&) {
         c.send_text(s.feedback(1.0, 1.0, 3).dump());
       }},
      {"not json", "bridge_protocol",
       [](test::ScriptedServer&, Connection& c, const Message&) { c.send_text("{\"type\":\"feedb"); }},
      {"binary", "bridge_protocol",
       [](test::ScriptedServer&, Connection& c, const Message&) { c.send_binary("\x01\x02"); }},
      {"stale", "bridge_stale",
       [](test::ScriptedServer& s, Connection& c, const Message&) {
         c.send_text(s.feedback(10.0, 4.0).dump());  // measured 6 s before it was sent
       }},
      {"clock going back", "bridge_stale",
       [](test::ScriptedServer& s, Connection& c, const Message&) {
         c.send_text(s.feedback(2.0, 2.0).dump());
         c.send_text(s.feedback(1.5, 1.5).dump());
       }},
      {"reply to another request", "bridge_protocol",
       [](test::ScriptedServer&, Connection& c, const Message& m) {
         c.send_text(json{{"type", "result"}, {"id", m.id + 7}}.dump());
       }},
      {"fault", "tracking_fault",
       [](test::ScriptedServer&, Connection& c, const Message& m) {
         c.send_text(json{{"type", "fault"}, {"id", m.id},
                          {"fault", {{"code", "tracking_fault"}, {"message", "lag"}, {"arm", "left"}}}}
                         .dump());
       }},
      {"malformed report", "bridge_protocol",
       [](test::ScriptedServer&, Connection& c, const Message& m) {
         c.send_text(json{{"type", "result"}, {"id", m.id}, {"report", {{"arms", 3}}}}.dump());
       }},
  };
  for (const auto& k : cases) {
    SCOPED_TRACE(k.name);
    test::ScriptedServer server;
    server.on_request([&](Connection& c, const Message& m) {
      if (m.type == "measure") c.send_text(server.state(m.id, 0.5, 0.5).dump());
      if (m.type == "execute") k.act(server, c, m);
    });
    auto remote = RemoteRobot::connect(server.endpoint(), quick());
    const auto r = remote->execute(slow_plan(*remote, 1.0));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, k.code) << r.error().message;
    EXPECT_FALSE(r.error().message.empty());
    if (k.code != "bridge_disconnected" && k.code != "tracking_fault") {
      // The client said stop before it let go of the connection.
      for (int i = 0; i < 20 && !server.received_type("stop"); ++i)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      EXPECT_TRUE(server.received_type("stop"));
    }
  }
}

TEST(RemoteRobot, AnInterruptDuringAMotionSendsTheStopOverTheWire) {
  // The server is another process's in real use: only the wire carries the operator's Ctrl+C.
  InterruptGuard guard;
  test::ScriptedServer server;
  std::atomic<std::int64_t> motion{0};
  server.on_request([&](Connection& c, const Message& m) {
    if (m.type == "measure") c.send_text(server.state(m.id, 0.5, 0.5).dump());
    if (m.type == "execute") {
      motion = m.id;
      c.send_text(server.feedback(0.6, 0.6).dump());
    }
    if (m.type == "stop" && motion != 0)
      c.send_text(json{{"type", "fault"}, {"id", motion.load()},
                       {"fault", {{"code", "interrupted"}, {"message", "stopped"}}}}
                      .dump());
  });
  RemoteOptions o = quick();
  o.stall_timeout_s = 5.0;
  auto remote = RemoteRobot::connect(server.endpoint(), o);
  const auto plan = slow_plan(*remote, 1.0);
  std::thread press([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    interrupt::request();
  });
  const auto r = remote->execute(plan);
  press.join();
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "interrupted") << r.error().message;
  EXPECT_TRUE(server.received_type("stop"));
  // And with the interrupt still set, the next motion is not even sent.
  const auto again = remote->execute(plan);
  ASSERT_FALSE(again);
  EXPECT_EQ(again.error().code, "interrupted");
  int executes = 0;
  for (const auto& t : server.received()) executes += t == "execute";
  EXPECT_EQ(executes, 1);
}

TEST(RemoteRobot, StaleOrMalformedStateIsRefusedAndALostConnectionIsReopened) {
  test::ScriptedServer server;
  std::atomic<int> measures{0};
  server.on_request([&](Connection& c, const Message& m) {
    if (m.type != "measure") return;
    const int n = ++measures;
    if (n == 1) c.send_text(server.state(m.id, 1.0, 1.0).dump());
    if (n == 2) c.close();  // the next one is answered on a new connection
    if (n == 3) c.send_text(server.state(m.id, 2.0, 2.0).dump());
    if (n == 4) c.send_text(server.state(m.id, 9.0, 3.0).dump());  // 6 s old
    if (n == 5) {
      auto s = server.state(m.id, 9.0, 9.0);
      s["arms"][0]["joint_pos"] = {1, 2};
      c.send_text(s.dump());
    }
  });
  auto remote = RemoteRobot::connect(server.endpoint(), quick());
  EXPECT_NO_THROW(remote->measure());
  EXPECT_NO_THROW(remote->measure()) << "reconnected and asked again";
  EXPECT_EQ(remote->stats().reconnects, 1);
  EXPECT_EQ(server.connections(), 2);
  try {
    remote->measure();
    FAIL() << "a stale state was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("stale"), std::string::npos) << e.what();
  }
  try {
    remote->measure();
    FAIL() << "a malformed state was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("state.arms[0].joint_pos"), std::string::npos) << e.what();
  }
}

TEST(RemoteRobot, ARestartedServerIsNotTakenForTheSameRobot) {
  test::ScriptedServer server;
  server.new_session_each_time();
  server.on_request([&](Connection& c, const Message&) { c.close(); });
  auto remote = RemoteRobot::connect(server.endpoint(), quick());
  for (int i = 0; i < 2; ++i) {
    try {
      remote->measure();
      FAIL() << "measured on a restarted server";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("restarted"), std::string::npos) << e.what();
    }
  }
  // Nor does a motion go to it.
  motion::Plan idle;
  idle.accepted = true;
  idle.arms.resize(2);
  idle.arms[0].arm = "left";
  idle.arms[1].arm = "right";
  const auto r = remote->execute(idle);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, "bridge_disconnected");
  EXPECT_FALSE(server.received_type("execute"));
}

TEST(RemoteRobot, OffLoopbackTheTokenIsRequiredAndChecked) {
  ServerOptions bad;
  bad.listen = parse_listen_address("0.0.0.0:0");
  EXPECT_THROW(validate(bad), std::invalid_argument) << "no token off loopback";
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  ServerOptions o;
  o.listen = parse_listen_address("0.0.0.0:0");
  o.token = "lab-token-0123456789";
  test::ServingThread serving(served, o);
  const auto refused = [&](const std::string& token, const std::string& why) {
    RemoteOptions ro = quick();
    ro.token = token;
    try {
      RemoteRobot::connect(serving.endpoint(), ro);
      ADD_FAILURE() << "connected with token \"" << token << "\"";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("unauthorized"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  refused("", "requires the shared token");
  refused("lab-token-0123456780", "wrong token");
  {
    // A stranger's stop, before it is refused, stops nothing of the next client's.
    auto stranger = Connection::connect(serving.endpoint(), 2.0);
    stranger->send_text(R"({"type":"stop"})");
    stranger->send_text(to_wire(Hello{}).dump());
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  RemoteOptions ro = quick();
  ro.token = o.token;
  auto remote = RemoteRobot::connect(serving.endpoint(), ro);
  EXPECT_EQ(remote->measure().size(), 2u);
  const auto moved = remote->execute(slow_plan(*remote, 1.0));
  EXPECT_TRUE(moved) << moved.error().code << ": " << moved.error().message;
  EXPECT_NE(serving.log().find("REACHABLE FROM OTHER MACHINES"), std::string::npos) << serving.log();
  EXPECT_NE(serving.log().find("refused: no token"), std::string::npos) << serving.log();
}

TEST(RemoteRobot, AnotherProtocolVersionIsRefusedByName) {
  const auto profile = load_robot_profile("yam");
  sim::SimRobot served(profile, "", {.cameras = false});
  test::ServingThread serving(served, {});
  auto conn = Connection::connect(serving.endpoint(), 2.0);
  json hello = to_wire(Hello{});
  hello["version"] = 2;
  conn->send_text(hello.dump());
  auto f = conn->receive(2.0);
  ASSERT_TRUE(f);
  const auto m = parse_message(f->data);
  EXPECT_EQ(m.type, "error");
  EXPECT_EQ(m.body["code"], "version");
}

}  // namespace
}  // namespace gptpolicy::robot::bridge
