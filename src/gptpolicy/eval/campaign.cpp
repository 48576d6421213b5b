#include "gptpolicy/eval/campaign.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <thread>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/eval/progress_line.hpp"
#include "gptpolicy/interrupt.hpp"

namespace gptpolicy::eval {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string option_value(const json& v) {
  if (v.is_string()) return v.get<std::string>();
  return v.dump();
}

// A child that runs one trial. It dies with the campaign (PR_SET_PDEATHSIG), so a killed
// campaign leaves no worker writing into a run directory the resume will reuse.
pid_t start_worker(const fs::path& binary, const std::vector<std::string>& args,
                   const fs::path& log, bool interactive) {
  std::vector<std::string> all{binary.string()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const int log_fd =
      interactive ? -1 : ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (!interactive && log_fd < 0)
    throw LedgerError("cannot create " + log.string() + ": " + std::strerror(errno));
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    if (log_fd >= 0) ::close(log_fd);
    throw LedgerError(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {  // only async-signal-safe calls until exec
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGPIPE, SIG_DFL);
    if (!interactive) {
      ::setpgid(0, 0);  // a Ctrl+C at the terminal reaches the campaign, which decides
      const int null_fd = ::open("/dev/null", O_RDONLY);
      if (null_fd >= 0) ::dup2(null_fd, 0);
      ::dup2(log_fd, 1);
      ::dup2(log_fd, 2);
    }
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  if (log_fd >= 0) ::close(log_fd);
  return pid;
}

std::string describe_exit(int status) {
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("killed by signal ") + ::strsignal(WTERMSIG(status));
  return "ended";
}

std::string identity_mismatch(const CampaignIdentity& stored, const CampaignIdentity& now) {
  std::vector<std::string> what;
  if (stored.plan_sha256 != now.plan_sha256) what.push_back("the plan");
  if (stored.code_commit != now.code_commit) what.push_back("the code");
  if (stored.references_sha256 != now.references_sha256) what.push_back("the references");
  if (stored.shard != now.shard)
    what.push_back("the shard (" + stored.shard + " then, " + now.shard + " now)");
  std::string out;
  for (size_t i = 0; i < what.size(); ++i) out += (i ? ", " : "") + what[i];
  return out;
}

std::string format_eta(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  std::ostringstream o;
  const long t = std::lround(s);
  if (t >= 3600)
    o << t / 3600 << "h" << std::setw(2) << std::setfill('0') << (t % 3600) / 60 << "m";
  else if (t >= 60)
    o << t / 60 << "m" << std::setw(2) << std::setfill('0') << t % 60 << "s";
  else
    o << t << "s";
  return o.str();
}

}  // namespace

std::vector<std::string> trial_arguments(const Plan& plan, const Trial& trial,
                                         const fs::path& run_dir, bool human_label) {
  const auto it = std::find_if(plan.policies.begin(), plan.policies.end(),
                               [&](const PlanPolicy& p) { return p.id == trial.policy; });
  if (it == plan.policies.end()) throw PlanError("plan: no policy \"" + trial.policy + "\"");
  std::vector<std::string> a{"run",
                             "--task",
                             trial.task,
                             "--context",
                             trial.condition,
                             "--policy",
                             it->policy,
                             "--seed",
                             std::to_string(trial.seed),
                             "--robot",
                             plan.robot,
                             "--max-decisions",
                             std::to_string(plan.max_decisions),
                             "--stop-on-success",
                             plan.stop_on_success ? "on" : "off",
                             "--label",
                             human_label ? "human" : "auto",
                             "--out",
                             run_dir.string()};
  if (it->model) a.insert(a.end(), {"--model", *it->model});
  if (it->base_url) a.insert(a.end(), {"--base-url", *it->base_url});
  for (const auto& [flag, value] : it->options.items()) {
    if (value.is_boolean()) {
      if (value.get<bool>()) a.push_back("--" + flag);
      continue;
    }
    a.insert(a.end(), {"--" + flag, option_value(value)});
  }
  return a;
}

CampaignResult run_campaign(const Plan& plan, const CampaignOptions& o, std::ostream& progress) {
  const auto trials = shard_trials(enumerate_trials(plan), o.shard);
  const fs::path ledger_file = o.out / "ledger.sqlite";
  std::error_code ec;
  if (o.resume && !fs::exists(ledger_file))
    throw LedgerError(o.out.string() + " holds no campaign to resume (no ledger.sqlite)");
  if (!o.resume && fs::exists(o.out) && !fs::is_empty(o.out, ec))
    throw LedgerError(o.out.string() + " exists and is not empty" +
                      (fs::exists(ledger_file) ? " (a campaign: --resume continues it)" : ""));
  if (o.binary.empty() || ::access(o.binary.c_str(), X_OK) != 0)
    throw LedgerError("cannot run the worker binary " + o.binary.string());
  const CampaignIdentity identity{
      plan.sha256, o.code_commit, o.references_sha256, plan.source,
      std::to_string(o.shard.index) + "/" + std::to_string(o.shard.count)};
  fs::create_directories(o.out / "trials", ec);
  if (ec) throw LedgerError("cannot create " + o.out.string() + ": " + ec.message());
  Ledger ledger = Ledger::open(o.out);
  if (const auto stored = ledger.identity()) {
    const std::string changed = identity_mismatch(*stored, identity);
    if (!changed.empty() && !o.force)
      throw LedgerError("cannot resume " + o.out.string() + ": " + changed +
                        " changed since the campaign started (--force resumes anyway)");
    if (!changed.empty())
      progress << "eval: resuming although " << changed << " changed (--force)\n";
  }
  ledger.set_identity(identity);
  ledger.add_trials(trials, plan);
  const int requeued = ledger.requeue_running();
  if (requeued) progress << "eval: " << requeued << " trials of a stopped campaign run again\n";

  CampaignResult result;
  result.trials = static_cast<int>(trials.size());
  std::map<std::string, Trial> by_key;
  for (const auto& t : trials) by_key[t.key()] = t;
  std::vector<Trial> queue;
  for (const auto& r : ledger.pending())
    if (by_key.count(r.trial.key())) queue.push_back(r.trial);
  result.already_done = result.trials - static_cast<int>(queue.size());
  const int workers =
      o.human_label
          ? 1
          : std::max(1, o.workers > 0 ? o.workers
                                      : static_cast<int>(std::thread::hardware_concurrency()));
  progress << "eval: " << plan.name << ": " << result.trials << " trials"
           << (o.shard.count > 1 ? " in shard " + identity.shard : "") << ", "
           << result.already_done << " already finished, " << queue.size() << " to run on "
           << workers << " worker" << (workers > 1 ? "s" : "") << "\n";

  struct Running {
    Trial trial;
    fs::path run_dir;
  };
  std::map<pid_t, Running> running;
  std::map<std::string, int> attempts;
  for (const auto& r : ledger.records()) attempts[r.trial.key()] = r.attempts;
  const auto start = std::chrono::steady_clock::now();
  int done_here = 0;
  size_t next = 0;
  const auto count_successes = [&] {
    int s = 0;
    for (const auto& r : ledger.records())
      s += r.state == TrialRecord::State::finished && r.metrics && r.metrics->outcome == "success";
    return s;
  };
  int successes = count_successes();
  int finished_total = result.already_done;
  ProgressLine line(progress, o.live_progress);
  const auto eta = [&] {
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return done_here == 0 ? std::string("?")
                          : format_eta(elapsed / done_here * (result.trials - finished_total));
  };
  const auto draw_status = [&] {
    std::ostringstream s;
    s << "eval: [" << finished_total << "/" << result.trials << "] success " << successes << "/"
      << finished_total << ", " << running.size() << " running, ETA " << eta();
    line.status(s.str());
  };
  const interrupt::SigintScope sigint;
  while (next < queue.size() || !running.empty()) {
    while (!interrupt::requested() && next < queue.size() &&
           static_cast<int>(running.size()) < workers) {
      const Trial t = queue[next++];
      const fs::path dir = o.out / "trials" / t.key();
      const fs::path run_dir = dir / "run";
      fs::create_directories(dir, ec);
      if (fs::exists(run_dir)) {  // an earlier attempt's, kept beside the new one
        const fs::path old = dir / ("attempt-" + std::to_string(attempts[t.key()]));
        fs::remove_all(old, ec);
        fs::rename(run_dir, old, ec);
        if (ec) throw LedgerError("cannot move " + run_dir.string() + " aside: " + ec.message());
      }
      if (o.human_label) {
        line.note("eval: trial " + t.key() + " (seed " + std::to_string(t.seed) +
                  "): reset the scene, then press Enter");
        if (!read_line_unbuffered(STDIN_FILENO)) {
          interrupt::request();
          --next;
          break;
        }
      }
      if (!ledger.claim(t.key(), fs::relative(run_dir, o.out).string())) continue;
      ++attempts[t.key()];
      const pid_t pid = start_worker(o.binary, trial_arguments(plan, t, run_dir, o.human_label),
                                     dir / "run.log", o.human_label);
      running[pid] = {t, run_dir};
      draw_status();
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) {
        if (interrupt::requested())
          for (const auto& [p, r] : running) ::kill(p, SIGINT);
        continue;
      }
      throw LedgerError(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const Running r = it->second;
    running.erase(it);
    const std::string key = r.trial.key();
    TrialMetrics m = TrialMetrics::from_run_dir(r.run_dir);
    const bool complete = WIFEXITED(status) && WEXITSTATUS(status) == 0 && m.error.empty();
    if (interrupt::requested() && (!complete || m.model_outcome == "interrupted")) {
      ledger.release(key);  // run again on --resume
      continue;
    }
    if (!complete && attempts[key] < o.max_attempts) {
      line.note("eval: " + key + ": the worker ended (" + describe_exit(status) +
                ") before its run was complete; it runs again");
      ledger.release(key);
      queue.push_back(r.trial);
      continue;
    }
    if (!complete && m.error.empty()) m.error = "the worker ended with " + describe_exit(status);
    if (!complete) m.outcome = "fault", ++result.faults;
    if (!ledger.finish(key, m)) continue;
    ++done_here;
    ++finished_total;
    successes += m.outcome == "success";
    std::ostringstream done;
    done << "eval: [" << finished_total << "/" << result.trials << "] " << key << ": "
         << m.outcome << " (" << m.model_outcome << ", " << m.decisions << " decisions, "
         << std::fixed << std::setprecision(1) << m.sim_time_s << " s simulated)";
    // A log gets the campaign's state on every trial's line; a terminal sees it redrawn below.
    if (!line.live()) done << "  success " << successes << "/" << finished_total << "  ETA " << eta();
    line.note(done.str());
    draw_status();
  }
  line.finish();
  result.finished = done_here;
  result.successes = count_successes();
  if (interrupt::requested())
    progress << "eval: interrupted; " << (result.trials - finished_total)
             << " trials left (--resume continues)\n";
  return result;
}

}  // namespace gptpolicy::eval
