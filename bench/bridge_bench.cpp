// What the robot bridge (issue 18) adds per decision on loopback: the robot calls of one
// decision (observe, the executor's human-in-workspace reading, a short motion, the next
// observation) against the same simulator in-process and through a server on 127.0.0.1, without
// images; and the image transfer of one observation (three 640x480 JPEGs) on its own.
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <thread>

#include "gptpolicy/robot/bridge/remote_robot.hpp"
#include "gptpolicy/robot/bridge/server.hpp"
#include "gptpolicy/sim/sim_robot.hpp"

namespace {

using namespace gptpolicy;

// The server of a simulator on a thread, for the benchmark's lifetime.
struct Served {
  std::ostringstream log;
  sim::SimRobot robot;
  std::unique_ptr<robot::bridge::Server> server;
  std::thread thread;
  explicit Served(bool cameras)
      : robot(robot::load_robot_profile("yam"), "", {.cameras = cameras}) {
    robot::bridge::ServerOptions o;
    o.listen = robot::bridge::parse_listen_address("127.0.0.1:0");
    o.log = &log;
    server = std::make_unique<robot::bridge::Server>(robot, o);
    thread = std::thread([this] { server->serve(); });
  }
  ~Served() {
    server->shutdown();
    thread.join();
  }
  robot::bridge::Endpoint endpoint() const {
    return robot::bridge::parse_robot_url("ws://127.0.0.1:" + std::to_string(server->port()));
  }
};

// 0.05 rad on the right arm's first joint, over 0.6 s: a short motion of a decision.
motion::Plan nudge(robot::Robot& r, double sign) {
  motion::Plan plan;
  plan.accepted = true;
  plan.duration_s = 0.6;
  plan.final_hold_s = 0.12;
  const auto m = r.measure();
  motion::ArmPlan left, right;
  left.arm = "left";
  right.arm = "right";
  right.moves = true;
  for (int k = 0; k <= 60; ++k) {
    Eigen::VectorXd q = m[1].joint_pos;
    q[0] += sign * 0.025 * (1.0 - std::cos(M_PI * k / 60.0));
    right.times.push_back(0.01 * k);
    right.joints.push_back(q);
  }
  plan.arms = {left, right};
  return plan;
}

void decision(robot::Robot& r, double& sign) {
  benchmark::DoNotOptimize(r.measure());
  benchmark::DoNotOptimize(r.human_in_workspace());
  const auto plan = nudge(r, sign);
  sign = -sign;
  auto e = r.execute(plan);
  if (!e) throw std::runtime_error(e.error().message);
  benchmark::DoNotOptimize(r.measure());
}

void BM_DecisionRobotCalls_InProcess(benchmark::State& state) {
  sim::SimRobot r(robot::load_robot_profile("yam"), "", {.cameras = false});
  double sign = 1.0;
  for (auto _ : state) decision(r, sign);
}
BENCHMARK(BM_DecisionRobotCalls_InProcess)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_DecisionRobotCalls_Bridge(benchmark::State& state) {
  Served s(false);
  auto r = robot::bridge::RemoteRobot::connect(s.endpoint(), {});
  double sign = 1.0;
  for (auto _ : state) decision(*r, sign);
  state.counters["requests_per_decision"] =
      static_cast<double>(r->stats().requests) / static_cast<double>(state.iterations());
  state.counters["feedback_per_decision"] =
      static_cast<double>(r->stats().feedback) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DecisionRobotCalls_Bridge)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Measure_InProcess(benchmark::State& state) {
  sim::SimRobot r(robot::load_robot_profile("yam"), "", {.cameras = false});
  for (auto _ : state) benchmark::DoNotOptimize(r.measure());
}
BENCHMARK(BM_Measure_InProcess)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_Measure_Bridge(benchmark::State& state) {
  Served s(false);
  auto r = robot::bridge::RemoteRobot::connect(s.endpoint(), {});
  for (auto _ : state) benchmark::DoNotOptimize(r->measure());
}
BENCHMARK(BM_Measure_Bridge)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_Capture_InProcess(benchmark::State& state) {
  sim::SimRobot r(robot::load_robot_profile("yam"), "");
  for (auto _ : state) benchmark::DoNotOptimize(r.capture());
}
BENCHMARK(BM_Capture_InProcess)->Unit(benchmark::kMillisecond)->UseRealTime();

// Rendering on the server, JPEG at quality 95 there, three binary frames, decoding here.
void BM_Capture_Bridge(benchmark::State& state) {
  Served s(true);
  auto r = robot::bridge::RemoteRobot::connect(s.endpoint(), {});
  for (auto _ : state) benchmark::DoNotOptimize(r->capture());
  state.counters["bytes_per_capture"] =
      static_cast<double>(r->stats().bytes_in) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Capture_Bridge)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
