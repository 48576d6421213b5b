// A campaign on a real single-node Slurm: the test starts munged, slurmctld and slurmd in the
// foreground (no systemd), submits scripts/slurm/campaign.sbatch as a two-task job array, merges
// the shards and checks the merged ledger against the same campaign run locally.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "gptpolicy/eval/ledger.hpp"
#include "support/run_binary.hpp"
#include "support/temp_dir.hpp"

namespace fs = std::filesystem;
using gptpolicy::testing::run_binary;
using gptpolicy::testing::run_command;
using nlohmann::json;

namespace {

// Four trials: the plug's oracle and noop, two repetitions; one shard each for two array tasks.
const json kPlan = {{"name", "slurm campaign"},
                    {"tasks", {{{"id", "remove_reinsert_plug"}, {"conditions", {"none"}}}}},
                    {"policies",
                     {{{"id", "oracle"}, {"policy", "scripted"}, {"options", {{"video-fps", 0}}}},
                      {{"id", "noop"}, {"policy", "noop"}, {"options", {{"video-fps", 0}}}}}},
                    {"repetitions", 2},
                    {"seed", 11},
                    {"max_decisions", 40}};

bool on_path(const std::string& tool) {
  return run_command("command -v " + tool + " >/dev/null 2>&1").exit_code == 0;
}

// A TCP port nobody listens on now (the kernel's choice for port 0).
int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

// One munged, slurmctld and slurmd, children of the test that die with it.
class SingleNodeSlurm {
 public:
  explicit SingleNodeSlurm(const fs::path& dir) : dir_(dir) {}
  ~SingleNodeSlurm() { stop(); }

  // Empty when the cluster answers with an idle node, else what went wrong.
  std::string start() {
    for (const char* d : {"munge", "state", "spool", "log"}) fs::create_directories(dir_ / d);
    fs::permissions(dir_ / "munge", fs::perms::owner_all, fs::perm_options::replace);
    const fs::path key = dir_ / "munge" / "munge.key";
    {
      std::ifstream random("/dev/urandom", std::ios::binary);
      std::string bytes(1024, '\0');
      random.read(bytes.data(), static_cast<std::streamsize>(bytes.size()));
      std::ofstream(key, std::ios::binary) << bytes;
    }
    fs::permissions(key, fs::perms::owner_read, fs::perm_options::replace);
    const std::string socket = (dir_ / "munge" / "socket").string();
    spawn({"munged", "--foreground", "--force", "--key-file=" + key.string(),
           "--socket=" + socket, "--pid-file=" + (dir_ / "munge" / "pid").string(),
           "--log-file=" + (dir_ / "log" / "munged.log").string(),
           "--seed-file=" + (dir_ / "munge" / "seed").string()},
          "munged.out");
    if (!wait_until([&] { return fs::exists(socket); })) return "munged did not start";

    std::string host = run_command("hostname -s").out;
    host = host.substr(0, host.find('\n'));
    const fs::path conf = dir_ / "slurm.conf";
    std::ofstream(conf) << "ClusterName=gptpolicy-test\n"
                        // Loopback addresses: no name resolution of the host needed.
                        << "SlurmctldHost=" << host << "(127.0.0.1)\n"
                        << "SlurmctldPort=" << free_port() << "\n"
                        << "SlurmdPort=" << free_port() << "\n"
                        << "SlurmUser=root\nSlurmdUser=root\n"
                        << "AuthType=auth/munge\nCredType=cred/munge\n"
                        << "AuthInfo=socket=" << socket << "\n"
                        << "StateSaveLocation=" << (dir_ / "state").string() << "\n"
                        << "SlurmdSpoolDir=" << (dir_ / "spool").string() << "\n"
                        << "SlurmctldPidFile=" << (dir_ / "slurmctld.pid").string() << "\n"
                        << "SlurmdPidFile=" << (dir_ / "slurmd.pid").string() << "\n"
                        << "SlurmctldLogFile=" << (dir_ / "log" / "slurmctld.log").string() << "\n"
                        << "SlurmdLogFile=" << (dir_ / "log" / "slurmd.log").string() << "\n"
                        // No cgroups in a container: track processes by their parent.
                        << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\n"
                        << "JobAcctGatherType=jobacct_gather/none\n"
                        << "AccountingStorageType=accounting_storage/none\n"
                        << "SelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
                        << "ReturnToService=2\nMpiDefault=none\n"
                        << "NodeName=" << host << " NodeAddr=127.0.0.1 CPUs=" << std::thread::hardware_concurrency()
                        << " State=UNKNOWN\n"
                        << "PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n";
    ::setenv("SLURM_CONF", conf.c_str(), 1);
    spawn({"slurmctld", "-D", "-i"}, "slurmctld.out");
    spawn({"slurmd", "-D", "-N", host}, "slurmd.out");
    if (!wait_until([] { return run_command("sinfo -h -o %t 2>/dev/null").out == "idle\n"; },
                    std::chrono::seconds(30)))
      return "no idle node: " + run_command("sinfo 2>&1; tail -5 " +
                                            (dir_ / "log" / "slurmctld.log").string() + " " +
                                            (dir_ / "log" / "slurmd.log").string() + " 2>&1")
                                    .out;
    return "";
  }

  void stop() {
    // slurmd first, so that no job step outlives the controller.
    for (auto it = pids_.rbegin(); it != pids_.rend(); ++it) {
      ::kill(*it, SIGTERM);
      bool gone = false;
      for (int i = 0; i < 100 && !gone; ++i) {
        gone = ::waitpid(*it, nullptr, WNOHANG) == *it;
        if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
      if (!gone) {
        ::kill(*it, SIGKILL);
        ::waitpid(*it, nullptr, 0);
      }
    }
    pids_.clear();
    ::unsetenv("SLURM_CONF");
  }

  std::string logs() const {
    return run_command("tail -n 20 " + (dir_ / "log").string() + "/* 2>&1").out;
  }

 private:
  void spawn(const std::vector<std::string>& argv, const std::string& log) {
    const std::string out = (dir_ / "log" / log).string();
    const pid_t pid = ::fork();
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execvp(args[0], args.data());
      ::_exit(127);
    }
    pids_.push_back(pid);
  }

  template <typename Ready>
  static bool wait_until(Ready ready, std::chrono::seconds limit = std::chrono::seconds(10)) {
    const auto end = std::chrono::steady_clock::now() + limit;
    while (std::chrono::steady_clock::now() < end) {
      if (ready()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return false;
  }

  fs::path dir_;
  std::vector<pid_t> pids_;
};

std::map<std::string, gptpolicy::eval::TrialRecord> finished(const fs::path& dir) {
  std::map<std::string, gptpolicy::eval::TrialRecord> out;
  for (const auto& r : gptpolicy::eval::Ledger::open(dir).records())
    if (r.state == gptpolicy::eval::TrialRecord::State::finished) out[r.trial.key()] = r;
  return out;
}

TEST(SlurmCampaign, AJobArrayOfTwoShardsMergesToTheLocalCampaign) {
  for (const char* tool : {"munged", "slurmctld", "slurmd", "sbatch", "sinfo"})
    if (!on_path(tool)) GTEST_SKIP() << tool << " is not installed (make deps installs it)";
  if (::geteuid() != 0) GTEST_SKIP() << "a test cluster's slurmd runs jobs as root";

  const fs::path root = gptpolicy::test::fresh_temp_dir("slurm");
  fs::create_directories(root);
  const fs::path plan = root / "plan.json", campaign = root / "campaign";
  std::ofstream(plan) << kPlan.dump(1);
  SingleNodeSlurm slurm(root / "cluster");
  const std::string problem = slurm.start();
  ASSERT_EQ(problem, "") << slurm.logs();

  // One CPU per array task, so both shards run at once on a two-core node.
  ::setenv("GPTPOLICY_BIN", GPTPOLICY_BINARY, 1);
  const auto submitted = run_command(
      "sbatch --parsable --wait --array=0-1 --cpus-per-task=1 --chdir=" + root.string() +
      " --output=" + (root / "job-%a.out").string() + " " + GPTPOLICY_SOURCE_DIR +
      "/scripts/slurm/campaign.sbatch " + plan.string() + " " + campaign.string() + " 2>&1");
  ::unsetenv("GPTPOLICY_BIN");
  ASSERT_EQ(submitted.exit_code, 0)
      << submitted.out << run_command("cat " + root.string() + "/job-*.out").out << slurm.logs();
  slurm.stop();

  // Each array task ran its own shard; together they hold every trial once.
  const auto s0 = finished(campaign / "shard-0"), s1 = finished(campaign / "shard-1");
  EXPECT_EQ(s0.size(), 2u);
  EXPECT_EQ(s1.size(), 2u);
  for (const auto& [key, rec] : s0) EXPECT_FALSE(s1.count(key)) << key << " ran in both shards";

  const fs::path merged = campaign / "merged", local = root / "local";
  const auto m = run_binary("eval merge " + (campaign / "shard-0").string() + " " +
                                (campaign / "shard-1").string() + " --out " + merged.string(),
                            "", true);
  ASSERT_EQ(m.exit_code, 0) << m.out;
  const auto l = run_binary("eval " + plan.string() + " --out " + local.string() + " --workers 2",
                            "", true);
  ASSERT_EQ(l.exit_code, 0) << l.out;
  const auto a = finished(local), b = finished(merged);
  ASSERT_EQ(a.size(), 4u);
  ASSERT_EQ(b.size(), 4u);
  for (const auto& [key, rec] : a) {
    ASSERT_TRUE(b.count(key)) << key;
    ASSERT_TRUE(rec.metrics && b.at(key).metrics) << key;
    EXPECT_EQ(rec.trial.seed, b.at(key).trial.seed) << key;
    EXPECT_EQ(rec.metrics->outcome, b.at(key).metrics->outcome) << key;
    EXPECT_EQ(rec.metrics->decisions, b.at(key).metrics->decisions) << key;
    EXPECT_DOUBLE_EQ(rec.metrics->sim_time_s, b.at(key).metrics->sim_time_s) << key;
    EXPECT_TRUE(fs::exists(merged / b.at(key).run_dir / "status.json")) << key;
  }
  fs::remove_all(root);
}

}  // namespace
