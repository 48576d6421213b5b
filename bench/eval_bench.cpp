// The campaign ledger's overhead per trial (issue 15): what the campaign adds to each episode
// besides starting the worker: claiming the row, reading the run directory, finishing the row
// (one durable SQLite transaction each, WAL with synchronous=FULL).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "gptpolicy/eval/ledger.hpp"
#include "gptpolicy/eval/plan.hpp"
#include "gptpolicy/eval/trial.hpp"

namespace fs = std::filesystem;
using namespace gptpolicy::eval;

namespace {

constexpr int kTrials = 400;  // rows per ledger: the claim and finish of each one is timed

fs::path scratch(const std::string& name) {
  const fs::path d = fs::temp_directory_path() /
                     ("gptpolicy_bench_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

Plan bench_plan() {
  return parse_plan(R"({"name": "bench", "tasks": [{"id": "remove_reinsert_plug",
    "conditions": ["none", "robot_video"]}], "policies": [{"id": "oracle", "policy": "scripted"}],
    "repetitions": )" + std::to_string(kTrials / 2) + R"(, "seed": 0, "max_decisions": 40})",
                    "bench.json");
}

// One real episode's run directory, written by the binary once for all repetitions.
const fs::path& run_dir() {
  static const fs::path dir = [] {
    const fs::path d = scratch("run") / "run";
    const std::string cmd = std::string(GPTPOLICY_BINARY) +
                            " run --task remove_reinsert_plug --seed 0 --policy scripted "
                            "--video-fps 0 --out " + d.string() + " > /dev/null 2>&1";
    if (std::system(cmd.c_str()) != 0) std::abort();
    return d;
  }();
  return dir;
}

void BM_LedgerClaimAndFinish(benchmark::State& state) {
  const Plan plan = bench_plan();
  const auto trials = enumerate_trials(plan);
  const fs::path dir = scratch("ledger");
  Ledger ledger = Ledger::open(dir);
  ledger.add_trials(trials, plan);
  const TrialMetrics metrics = TrialMetrics::from_run_dir(run_dir());
  size_t i = 0;
  for (auto _ : state) {
    const std::string& key = trials[i++ % trials.size()].key();
    if (!ledger.claim(key, "trials/" + key + "/run")) state.SkipWithError("claim refused");
    if (!ledger.finish(key, metrics)) state.SkipWithError("finish refused");
  }
  fs::remove_all(dir);
}
BENCHMARK(BM_LedgerClaimAndFinish)->Iterations(kTrials)->Unit(benchmark::kMillisecond);

void BM_TrialMetricsFromRunDir(benchmark::State& state) {
  const fs::path& run = run_dir();
  for (auto _ : state) benchmark::DoNotOptimize(TrialMetrics::from_run_dir(run));
}
BENCHMARK(BM_TrialMetricsFromRunDir)->Unit(benchmark::kMillisecond);

}  // namespace
