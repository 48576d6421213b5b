// `gptpolicy eval`, `eval merge` and `report` through the real binary: a campaign killed with
// kill -9 resumes with every trial exactly once, a changed plan is refused on resume, two shards
// merged equal one local run, and the report's numbers equal those recomputed from the runs.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "gptpolicy/eval/ledger.hpp"
#include "gptpolicy/eval/plan.hpp"
#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using gptpolicy::testing::run_binary;
using nlohmann::json;

namespace {

// Six short trials: the plug's oracle (about 10 decisions) and noop, three repetitions.
const json kPlan = {{"name", "plug campaign"},
                    {"tasks", {{{"id", "remove_reinsert_plug"}, {"conditions", {"none"}}}}},
                    {"policies",
                     {{{"id", "oracle"}, {"policy", "scripted"}, {"options", {{"video-fps", 0}}}},
                      {{"id", "noop"}, {"policy", "noop"}, {"options", {{"video-fps", 0}}}}}},
                    {"repetitions", 3},
                    {"seed", 4},
                    {"max_decisions", 40}};

class Campaign : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = gptpolicy::test::fresh_temp_dir("campaign");
    fs::create_directories(root_);
    plan_ = root_ / "plan.json";
    std::ofstream(plan_) << kPlan.dump(1);
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string eval(const fs::path& out, const std::string& more = "") const {
    return "eval " + plan_.string() + " --out " + out.string() + " " + more;
  }
  static std::map<std::string, gptpolicy::eval::TrialRecord> finished(const fs::path& dir) {
    std::map<std::string, gptpolicy::eval::TrialRecord> out;
    for (const auto& r : gptpolicy::eval::Ledger::open(dir).records())
      if (r.state == gptpolicy::eval::TrialRecord::State::finished) out[r.trial.key()] = r;
    return out;
  }
  fs::path root_, plan_;
};

json read_json(const fs::path& p) {
  std::ifstream in(p);
  return json::parse(in, nullptr, false);
}

TEST_F(Campaign, AKilledCampaignResumesWithEveryTrialExactlyOnce) {
  const fs::path out = root_ / "c";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int null_fd = ::open("/dev/null", O_WRONLY);
    ::dup2(null_fd, 2);
    ::execl(GPTPOLICY_BINARY, GPTPOLICY_BINARY, "eval", plan_.c_str(), "--out", out.c_str(),
            "--workers", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Kill the campaign once a trial has finished and the next one is running.
  bool mid = false;
  for (int i = 0; i < 600 && !mid; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    if (!fs::exists(out / "ledger.sqlite")) continue;
    try {
      int done = 0, running = 0;
      for (const auto& r : gptpolicy::eval::Ledger::open(out).records()) {
        done += r.state == gptpolicy::eval::TrialRecord::State::finished;
        running += r.state == gptpolicy::eval::TrialRecord::State::running;
      }
      mid = done >= 1 && running == 1 && done < 6;
    } catch (const std::exception&) {
    }
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(mid) << "the campaign never had a finished and a running trial";
  const auto before = finished(out);
  ASSERT_GE(before.size(), 1u);

  const auto r = run_binary(eval(out, "--resume --workers 2"), "", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("1 trials of a stopped campaign run again"), std::string::npos) << r.out;
  const auto after = finished(out);
  ASSERT_EQ(after.size(), 6u);
  std::set<std::string> run_dirs;
  for (const auto& [key, rec] : after) {
    run_dirs.insert(rec.run_dir);
    // The trials finished before the kill are the same rows, untouched.
    if (before.count(key)) {
      EXPECT_EQ(rec.metrics->to_json(), before.at(key).metrics->to_json());
    }
    // Each row's numbers are its own run directory's (recomputed from status.json here).
    const json status_json = read_json(out / rec.run_dir / "status.json");
    EXPECT_EQ(status_json["decisions"], rec.metrics->decisions) << key;
    EXPECT_EQ(status_json["outcome"], rec.metrics->outcome) << key;
    EXPECT_EQ(rec.trial.policy == "oracle", rec.metrics->outcome == "success") << key;
  }
  EXPECT_EQ(run_dirs.size(), 6u);
  // A resume of a finished campaign runs nothing again.
  const auto again = run_binary(eval(out, "--resume"), "", true);
  EXPECT_EQ(again.exit_code, 0) << again.out;
  EXPECT_NE(again.out.find("6 already finished, 0 to run"), std::string::npos) << again.out;
}

TEST_F(Campaign, AWorkerKilledMidTrialRunsAgainAndTheTrialCountsOnce) {
  json small = kPlan;
  small["repetitions"] = 2;
  small["policies"] = json::array({kPlan["policies"][0]});  // the oracle: seconds per trial
  std::ofstream(plan_) << small.dump();
  const fs::path out = root_ / "w", log = root_ / "w.log";
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, 2);
    ::execl(GPTPOLICY_BINARY, GPTPOLICY_BINARY, "eval", plan_.c_str(), "--out", out.c_str(),
            "--workers", "1", static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // The campaign's only child is the worker: kill it once its run has started recording.
  pid_t worker = 0;
  const std::string children =
      "/proc/" + std::to_string(pid) + "/task/" + std::to_string(pid) + "/children";
  for (int i = 0; i < 600 && worker == 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    std::ifstream in(children);
    pid_t child = 0;
    if (!(in >> child)) continue;
    std::error_code ec;  // no trials/ yet: nothing to look at
    for (const auto& e : fs::directory_iterator(out / "trials", ec))
      if (fs::exists(e.path() / "run" / "events.jsonl")) worker = child;
  }
  ASSERT_NE(worker, 0) << "no worker was seen recording";
  ::kill(worker, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::ifstream in(log);
  const std::string said((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << said;
  EXPECT_NE(said.find("killed by signal"), std::string::npos) << said;
  EXPECT_NE(said.find("it runs again"), std::string::npos) << said;
  const auto rows = gptpolicy::eval::Ledger::open(out).records();
  ASSERT_EQ(rows.size(), 2u);
  int retried = 0;
  for (const auto& r : rows) {
    EXPECT_EQ(r.state, gptpolicy::eval::TrialRecord::State::finished) << r.trial.key();
    ASSERT_TRUE(r.metrics) << r.trial.key();
    EXPECT_EQ(r.metrics->outcome, "success") << r.trial.key();
    if (r.attempts == 2) {
      ++retried;
      // The killed attempt is kept beside the run that counts.
      EXPECT_TRUE(fs::exists(out / "trials" / r.trial.key() / "attempt-1")) << r.trial.key();
    }
  }
  EXPECT_EQ(retried, 1);
}

TEST_F(Campaign, AResumeWithAChangedPlanIsRefusedAndANewCampaignNeedsAnEmptyDirectory) {
  json small = kPlan;
  small["repetitions"] = 1;
  small["policies"] = json::array({kPlan["policies"][1]});  // noop only: instant
  std::ofstream(plan_) << small.dump();
  const fs::path out = root_ / "c";
  const auto first = run_binary(eval(out), "", true);
  ASSERT_EQ(first.exit_code, 0) << first.out;
  // Again without --resume: refused, nothing run.
  const auto twice = run_binary(eval(out), "", true);
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.out.find("--resume continues it"), std::string::npos) << twice.out;
  small["max_decisions"] = 7;
  std::ofstream(plan_) << small.dump();
  const auto changed = run_binary(eval(out, "--resume"), "", true);
  EXPECT_EQ(changed.exit_code, 2);
  EXPECT_NE(changed.out.find("the plan changed"), std::string::npos) << changed.out;
  EXPECT_EQ(finished(out).size(), 1u);
  const auto forced = run_binary(eval(out, "--resume --force"), "", true);
  EXPECT_EQ(forced.exit_code, 0) << forced.out;
  // A broken plan is refused before the directory exists.
  std::ofstream(plan_) << R"({"name": "x", "tasks": [], "policies": []})";
  const auto broken = run_binary(eval(root_ / "never"), "", true);
  EXPECT_EQ(broken.exit_code, 2);
  EXPECT_FALSE(fs::exists(root_ / "never"));
}

TEST_F(Campaign, TwoShardsMergedEqualOneLocalRunAndTheReportRecomputes) {
  const fs::path local = root_ / "local", s0 = root_ / "s0", s1 = root_ / "s1",
                 merged = root_ / "merged";
  ASSERT_EQ(run_binary(eval(local, "--workers 2"), "", true).exit_code, 0);
  ASSERT_EQ(run_binary(eval(s0, "--shard 0/2 --workers 1"), "", true).exit_code, 0);
  ::setenv("SLURM_ARRAY_TASK_ID", "1", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "2", 1);
  const auto shard1 = run_binary(eval(s1, "--shard auto --workers 1"), "", true);
  ::unsetenv("SLURM_ARRAY_TASK_ID");
  ::unsetenv("SLURM_ARRAY_TASK_COUNT");
  ASSERT_EQ(shard1.exit_code, 0) << shard1.out;
  EXPECT_EQ(finished(s0).size() + finished(s1).size(), 6u);
  const auto m = run_binary(
      "eval merge " + s0.string() + " " + s1.string() + " --out " + merged.string(), "", true);
  ASSERT_EQ(m.exit_code, 0) << m.out;
  const auto a = finished(local), b = finished(merged);
  ASSERT_EQ(a.size(), 6u);
  ASSERT_EQ(b.size(), 6u);
  for (const auto& [key, rec] : a) {
    ASSERT_TRUE(b.count(key)) << key;
    const auto& x = *rec.metrics;
    const auto& y = *b.at(key).metrics;
    EXPECT_EQ(x.outcome, y.outcome) << key;
    EXPECT_EQ(x.decisions, y.decisions) << key;
    EXPECT_DOUBLE_EQ(x.sim_time_s, y.sim_time_s) << key;
    EXPECT_EQ(x.progress, y.progress) << key;
  }
  // The merged ledger's run directories resolve from the merged campaign.
  for (const auto& [key, rec] : b) EXPECT_TRUE(fs::exists(merged / rec.run_dir / "status.json"));

  // The report of the local campaign, checked against the run directories themselves.
  const auto rep = run_binary("report " + local.string(), "", true);
  ASSERT_EQ(rep.exit_code, 0) << rep.out;
  std::map<std::string, std::pair<int, std::vector<int>>> by_policy;  // successes, decisions
  for (const auto& e : fs::directory_iterator(local / "trials")) {
    const json s = read_json(e.path() / "run" / "status.json");
    const std::string key = e.path().filename().string();
    const std::string policy =
        key.substr(key.find(".none.") + 6, key.rfind(".r") - key.find(".none.") - 6);
    by_policy[policy].first += s["outcome"] == "success";
    by_policy[policy].second.push_back(s["decisions"].get<int>());
  }
  const json summary = read_json(local / "summary.json");
  ASSERT_TRUE(summary["cells"].is_array()) << summary.dump();
  ASSERT_EQ(summary["cells"].size(), 2u);
  for (const auto& cell : summary["cells"]) {
    const auto& [successes, decisions] = by_policy.at(cell["policy"].get<std::string>());
    EXPECT_EQ(cell["trials"], 3);
    EXPECT_EQ(cell["successes"], successes);
    double mean = 0;
    for (int d : decisions) mean += d / 3.0;
    EXPECT_NEAR(cell["mean_decisions"].get<double>(), mean, 1e-9);
  }
  EXPECT_TRUE(fs::exists(local / "report.html"));
}

TEST(CampaignPlan, EveryOptionAPlanMaySetIsARunFlag) {
  const auto help = run_binary("run --help");
  for (const auto& name : gptpolicy::eval::plan_option_names())
    EXPECT_NE(help.out.find("--" + name), std::string::npos) << name;
}

}  // namespace

TEST_F(Campaign, HumanLabelsAskForAResetBeforeAndTheOutcomeAfterEachTrial) {
  json small = kPlan;
  small["repetitions"] = 1;  // oracle then noop, labelled the other way round
  std::ofstream(plan_) << small.dump();
  const fs::path out = root_ / "h";
  // Per trial: Enter for the reset, then the label; one stdin shared by campaign and runs.
  const auto r = run_binary(eval(out, "--label human"), "\nn\n\ny\n", true);
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto prompts = [&](const std::string& what) {
    size_t n = 0;
    for (size_t at = r.out.find(what); at != std::string::npos; at = r.out.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(prompts("reset the scene, then press Enter"), 2u) << r.out;
  EXPECT_EQ(prompts("Did the episode succeed? [y/n]"), 2u) << r.out;
  const auto rows = finished(out);
  ASSERT_EQ(rows.size(), 2u);
  for (const auto& [key, rec] : rows) {
    EXPECT_EQ(rec.metrics->outcome_source, "human") << key;
    // The operator's label, not the simulator's check: the oracle succeeded, noop did not.
    EXPECT_EQ(rec.metrics->outcome, rec.trial.policy == "oracle" ? "failure" : "success") << key;
    const json s = read_json(out / rec.run_dir / "status.json");
    EXPECT_EQ(s["outcome_source"], "human") << key;
    EXPECT_EQ(s["simulator_check"]["success"], rec.trial.policy == "oracle") << key;
  }
}

TEST_F(Campaign, OnATerminalTheProgressLineIsRedrawnInPlaceAndInALogItIsPlainLines) {
  json small = kPlan;
  small["repetitions"] = 2;
  small["policies"] = json::array({kPlan["policies"][1]});  // noop only: instant
  std::ofstream(plan_) << small.dump();
  const std::string cmd = std::string(GPTPOLICY_BINARY) + " " + eval(root_ / "tty");
  // script(1) gives the campaign a pseudo-terminal as its standard error.
  const auto tty = gptpolicy::testing::run_command(
      "script -qec '" + cmd + "' /dev/null < /dev/null");
  ASSERT_EQ(tty.exit_code, 0) << tty.out;
  EXPECT_NE(tty.out.find("\r\033[Keval: [2/2] success 0/2, 0 running"), std::string::npos)
      << tty.out;
  const auto log = run_binary(eval(root_ / "log"), "", true);
  ASSERT_EQ(log.exit_code, 0) << log.out;
  EXPECT_EQ(log.out.find('\r'), std::string::npos) << log.out;
  EXPECT_EQ(log.out.find('\033'), std::string::npos) << log.out;
  EXPECT_NE(log.out.find("] remove_reinsert_plug.none.noop.r1: failure"), std::string::npos)
      << log.out;
  EXPECT_NE(log.out.find("success 0/2  ETA"), std::string::npos) << log.out;
}
