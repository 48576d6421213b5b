// Start-up of the commands that do not render (issue 9: under 50 ms): wall time from spawn to
// exit of the real binary, and the number of shared libraries it loads (ldd).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

extern char** environ;

namespace {

const std::string kBinary = GPTPOLICY_BINARY;

// Runs the binary with args, stdin from input (or /dev/null), output discarded; returns the
// child's CPU time (user + system, ms), which a busy machine inflates less than wall time.
double run_once(const std::vector<std::string>& args, const char* input) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, input ? input : "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  std::vector<char*> argv{const_cast<char*>(kBinary.c_str())};
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = -1;
  rusage usage{};
  if (posix_spawn(&pid, kBinary.c_str(), &actions, nullptr, argv.data(), environ) == 0)
    ::wait4(pid, nullptr, 0, &usage);
  posix_spawn_file_actions_destroy(&actions);
  const auto ms = [](const timeval& t) { return t.tv_sec * 1e3 + t.tv_usec / 1e3; };
  return ms(usage.ru_utime) + ms(usage.ru_stime);
}

double library_count() {
  std::FILE* p = ::popen(("ldd " + kBinary + " | wc -l").c_str(), "r");
  int n = 0;
  if (p) {
    if (std::fscanf(p, "%d", &n) != 1) n = 0;
    ::pclose(p);
  }
  return n;
}

void startup(benchmark::State& state, std::vector<std::string> args, const char* input) {
  double cpu_ms = 0;
  for (auto _ : state) cpu_ms += run_once(args, input);
  state.counters["child_cpu_ms"] = cpu_ms / static_cast<double>(state.iterations());
  state.counters["libraries"] = library_count();
}

const char* reply_file() {
  static const std::string path = [] {
    const std::string p = "/tmp/gptpolicy_bench_reply_" + std::to_string(::getpid()) + ".json";
    std::ofstream(p) << R"({"name": "done", "arguments": {"summary": "the blocks form a T"}})";
    return p;
  }();
  return path.c_str();
}

void BM_StartupHelp(benchmark::State& state) { startup(state, {"--help"}, nullptr); }
void BM_StartupProtocolValidate(benchmark::State& state) {
  startup(state, {"protocol", "validate"}, reply_file());
}
void BM_StartupTasks(benchmark::State& state) { startup(state, {"tasks"}, nullptr); }

// 20 runs per repetition; make bench asks for repetitions and reports their median.
BENCHMARK(BM_StartupHelp)->Iterations(20)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StartupProtocolValidate)->Iterations(20)->UseRealTime()->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StartupTasks)->Iterations(20)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
