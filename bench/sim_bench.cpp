// Simulator figures of issue 4: physics steps per second, render time per camera frame, and the
// real-time factor of an episode with three cameras rendered at 10 Hz; issue 11: the real-time
// factor of every task's scripted oracle, as `gptpolicy run` runs it; issue 14: Morphi Kino's four
// cameras at 1280 x 720 and 640 x 360.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <iostream>

#include "gptpolicy/agent/episode_setup.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace {

using namespace gptpolicy;

std::unique_ptr<sim::SimRobot> make_robot(bool cameras, const std::string& robot = "yam") {
  static const auto task = sim::make_task("tabletop");
  auto r = std::make_unique<sim::SimRobot>(robot::load_robot_profile(robot), task->objects_xml(),
                                           sim::SimOptions{.cameras = cameras});
  task->reset(*r, 1);
  return r;
}

void BM_PhysicsStep(benchmark::State& state) {
  auto robot = make_robot(false);
  for (auto _ : state) robot->step(1);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_PhysicsStep);

void BM_RenderFrame(benchmark::State& state) {
  auto robot = make_robot(true);
  const auto* m = robot->model();
  sim::Renderer renderer(m, 640, 480);
  const int cam = static_cast<int>(state.range(0));
  state.SetLabel(mj_id2name(m, mjOBJ_CAMERA, cam));
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(robot->data(), cam));
}
BENCHMARK(BM_RenderFrame)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// Two arms move through a bimanual chunk while all three cameras render every 0.1 s of sim time.
void BM_EpisodeRealTimeFactor(benchmark::State& state) {
  auto robot = make_robot(true);
  motion::Planner planner(robot->profile().model, robot->profile().motion);
  motion::PlanScratch scratch;
  const auto down = [](double x, double y, double z) {
    return *geometry::pose_from_xyzquat(std::array<double, 7>{x, y, z, 0, 1, 0, 0});
  };
  const std::vector<std::string> arms = {"left", "right"};
  double sim_s = 0.0, wall_s = 0.0;
  int frames = 0;
  robot->set_observer(0.1, [&](sim::SimRobot& r) { frames += static_cast<int>(r.capture().size()); });
  for (auto _ : state) {
    const auto start = std::chrono::steady_clock::now();
    const double t0 = robot->now();
    for (const auto& targets : {std::vector<motion::Waypoint>{{down(0.3, 0.0, 0.15), down(0.3, 0.0, 0.15)},
                                                              {down(0.25, -0.05, 0.08), down(0.35, 0.05, 0.1)}},
                                std::vector<motion::Waypoint>{{down(0.3, 0.0, 0.15), down(0.3, 0.0, 0.15)}}}) {
      const auto m = robot->measure();
      const auto plan = planner.plan(targets, {m[0].joint_pos, m[1].joint_pos}, arms, scratch);
      if (!plan.accepted) state.SkipWithError(plan.rejection->message.c_str());
      robot->execute(plan);
    }
    sim_s += robot->now() - t0;
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  state.counters["real_time_factor"] = sim_s / wall_s;
  state.counters["frames_per_sim_s"] = frames / sim_s;
}
BENCHMARK(BM_EpisodeRealTimeFactor)->Unit(benchmark::kMillisecond)->Iterations(2);

// Issue 14: one observation of Morphi Kino's four cameras (head, chest, two wrists) at the
// profile's live size (1280 x 720) and at the documented lower size (kino_lowres: 640 x 360).
void BM_KinoCapture(benchmark::State& state) {
  static const auto task = sim::make_task("movable_exploration");
  const bool low = state.range(0) == 1;
  sim::SimRobot robot(robot::load_robot_profile(low ? "kino_lowres" : "kino"), task->objects_xml());
  task->reset(robot, 0);
  state.SetLabel(std::to_string(robot.image_width()) + "x" + std::to_string(robot.image_height()));
  for (auto _ : state) benchmark::DoNotOptimize(robot.capture());
  state.counters["cameras"] = static_cast<double>(robot.profile().cameras.size());
}
BENCHMARK(BM_KinoCapture)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// Drops the runner's reports: the figure is the simulation and the cameras, not the disk.
class NullObserver : public agent::EpisodeObserver {
 public:
  void event(nlohmann::json) override {}
  void frame(int, const std::string&, const std::vector<std::uint8_t>&,
             agent::FrameSource) override {}
  void progress(const nlohmann::json&) override {}
  void usage(const nlohmann::json&) override {}
};

constexpr int kOracleDecisions = 12;

// The scripted oracle through the executor for kOracleDecisions decisions (seed 0, context
// none), the three cameras rendered for every observation and JPEG-encoded every 0.1 s of
// simulated time (the run's default video): simulated seconds per wall second.
void BM_TaskOracleRealTimeFactor(benchmark::State& state, const std::string& task) {
  double sim_s = 0.0, wall_s = 0.0;
  int decisions = 0;
  for (auto _ : state) {
    state.PauseTiming();
    agent::EpisodeConfig c;
    c.task = task;
    // A task of the room scene runs on the mobile embodiment (issue 14).
    c.robot = sim::make_task(task)->info().scene == "room" ? "kino" : "yam";
    c.context = "none";
    c.policy = "scripted";
    c.max_decisions = kOracleDecisions;
    c.out = (std::filesystem::temp_directory_path() /
             ("gptpolicy_bench_never_written_" + std::to_string(::getpid())))
                .string();
    agent::EpisodeSetup setup(agent::validate(c), -1, std::cerr);
    NullObserver observer;
    setup.simulator()->set_observer(0.1, [](sim::SimRobot& r) {
      for (const auto& f : r.capture())
        benchmark::DoNotOptimize(perception::encode_jpeg(f.image, 80));
    });
    agent::EpisodeRunner runner(setup.robot(), setup.provider(), observer, setup.options());
    state.ResumeTiming();
    const auto start = std::chrono::steady_clock::now();
    const auto result = runner.run();
    wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    sim_s += result.sim_time_s;
    decisions += result.decisions;
    setup.simulator()->set_observer(0.0, nullptr);
  }
  state.counters["real_time_factor"] = wall_s > 0 ? sim_s / wall_s : 0.0;
  state.counters["decisions"] = benchmark::Counter(decisions, benchmark::Counter::kAvgIterations);
  state.counters["sim_s"] = benchmark::Counter(sim_s, benchmark::Counter::kAvgIterations);
}

// One benchmark per task with an oracle, registered from the task files at start-up.
[[maybe_unused]] const bool kRegistered = [] {
  for (const auto& id : sim::task_ids())
    if (sim::make_task(id)->has_oracle())
      benchmark::RegisterBenchmark(("BM_TaskOracleRealTimeFactor/" + id).c_str(),
                                   BM_TaskOracleRealTimeFactor, id)
          ->Unit(benchmark::kSecond)
          ->Iterations(1);
  return true;
}();

}  // namespace
