// Safety figures of issue 16: the planner's 0.3 m bimanual move_to alone, and the plan-time
// safety check of that plan (both arms together against each other and the scene), with the
// shipped YAM and ARX X5 profiles. Arg 0: YAM, 1: ARX X5; the "inward" variants send both TCPs
// towards the middle, where more pairs come within the cut-off and need exact distances.
#include <benchmark/benchmark.h>

#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/safety/collision_model.hpp"
#include "gptpolicy/safety/runtime_monitor.hpp"
#include "gptpolicy/safety/trajectory_check.hpp"

namespace {

using namespace gptpolicy;

const robot::RobotProfile& profile(int i) {
  static const robot::RobotProfile yam = robot::load_robot_profile("yam");
  static const robot::RobotProfile arx = robot::load_robot_profile("arx_x5");
  return i == 0 ? yam : arx;
}

const safety::CollisionModel& model(int i) {
  static const auto build = [](const robot::RobotProfile& p) {
    return safety::CollisionModel::build(p.model, p.urdf, {p.arms[0].name, p.arms[1].name},
                                         {p.arms[0].base_in_world, p.arms[1].base_in_world},
                                         p.safety);
  };
  static const safety::CollisionModel yam = build(profile(0));
  static const safety::CollisionModel arx = build(profile(1));
  return i == 0 ? yam : arx;
}

// A 0.3 m bimanual move_to from home: YAM's is the motion bench's (each TCP down and away
// from the other arm); the ARX X5, whose home TCP is lower, goes mostly sideways (the YAM
// direction is out of its reach). The inward variant mirrors it in y (each TCP towards the
// other arm; the ARX TCPs then cross, and the check refuses the plan).
motion::Waypoint move_to(const robot::RobotProfile& p, bool inward) {
  const geometry::Pose home = p.model.fk(p.home_joints);
  const double s = inward ? -1.0 : 1.0;
  const bool yam = p.name == "yam";
  const Eigen::Vector3d d =
      yam ? Eigen::Vector3d(-0.077, 0.15, -0.243) : Eigen::Vector3d(0.2, 1.0, -0.2);
  motion::Waypoint w(2);
  w[0] = home;
  w[0]->position += Eigen::Vector3d(d.x(), s * d.y(), d.z()).normalized() * 0.3;
  w[1] = home;
  w[1]->position += Eigen::Vector3d(d.x(), -s * d.y(), d.z()).normalized() * 0.3;
  return w;
}

motion::Plan plan_of(const robot::RobotProfile& p, bool inward, motion::PlanScratch& scratch) {
  const motion::Planner planner(p.model, p.motion);
  return planner.plan({move_to(p, inward)}, {p.home_joints, p.home_joints}, {"left", "right"},
                      scratch);
}

void plan_bench(benchmark::State& state, bool inward) {
  const auto& p = profile(static_cast<int>(state.range(0)));
  motion::PlanScratch scratch;
  bool accepted = true;
  for (auto _ : state) {
    const auto plan = plan_of(p, inward, scratch);
    accepted = accepted && plan.accepted;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["accepted"] = accepted;
}

void check_bench(benchmark::State& state, bool inward) {
  const int i = static_cast<int>(state.range(0));
  const auto& p = profile(i);
  motion::PlanScratch ps;
  const auto plan = plan_of(p, inward, ps);
  if (!plan.accepted) {  // a planner refusal: nothing to check
    state.SkipWithError("the plan was not accepted");
    return;
  }
  const std::vector<Eigen::VectorXd> q0 = {p.home_joints, p.home_joints};
  safety::CheckScratch scratch;
  safety::SafetyVerdict v;
  for (auto _ : state) {
    v = safety::check_plan(model(i), plan, q0, scratch);
    benchmark::DoNotOptimize(v);
  }
  state.counters["accepted"] = v.accepted;
  state.counters["samples"] = v.samples_checked;
  state.counters["min_separation_mm"] = 1e3 * v.min_separation_m;
}

void BM_PlanBimanualMoveTo(benchmark::State& s) { plan_bench(s, false); }
void BM_SafetyCheckBimanualMoveTo(benchmark::State& s) { check_bench(s, false); }
void BM_PlanBimanualMoveToInward(benchmark::State& s) { plan_bench(s, true); }
void BM_SafetyCheckBimanualMoveToInward(benchmark::State& s) { check_bench(s, true); }
BENCHMARK(BM_PlanBimanualMoveTo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SafetyCheckBimanualMoveTo)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlanBimanualMoveToInward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SafetyCheckBimanualMoveToInward)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One run-time monitor tick (the simulator calls it at every control step).
void BM_MonitorTick(benchmark::State& state) {
  const int i = static_cast<int>(state.range(0));
  const auto& p = profile(i);
  safety::RuntimeMonitor mon(model(i));
  safety::TickMeasurement m;
  m.joints = {p.home_joints, p.home_joints};
  for (auto _ : state) benchmark::DoNotOptimize(mon.check(m));
}
BENCHMARK(BM_MonitorTick)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
