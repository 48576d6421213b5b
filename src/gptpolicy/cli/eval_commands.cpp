// `gptpolicy eval PLAN --out DIR ...`, `gptpolicy eval merge`, `gptpolicy report DIR` (issue 15).
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>
#include <set>

#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/reference_inputs_digest.hpp"
#include "gptpolicy/cli/task_references.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/eval/campaign.hpp"
#include "gptpolicy/eval/ledger.hpp"
#include "gptpolicy/eval/report.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::cli {
namespace fs = std::filesystem;

namespace {

struct EvalOptions {
  std::string plan, out, shard = "0/1";
  int workers = 0;
  bool resume = false, force = false;
  std::string label = "auto";
  std::string stop_on_success;  //!< "": the plan's
};

// The task references every recorded-demonstration trial uses, made now (one at a time, before
// the workers start) and named by their cache keys: the campaign's references identity.
std::string prepare_references(const eval::Plan& plan) {
  const auto profile = robot::load_robot_profile(plan.robot);
  std::set<std::string> keys;
  for (const auto& pt : plan.tasks) {
    const auto task = sim::make_task(pt.id);
    for (const auto& c : pt.conditions) {
      if (!is_recorded_condition(c)) continue;
      const ReferenceSpec spec = reference_spec(*task, c);
      ensure_task_reference(*task, profile, plan.robot, spec, false, std::cerr);
      keys.insert(pt.id + " " + c + " " + task_reference_key(*task, profile, spec));
    }
  }
  std::string all = kReferenceInputsDigest;
  for (const auto& k : keys) all += "\n" + k;
  return context::content_hash(all);
}

fs::path self_binary() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p;
}

void run_eval(const EvalOptions& o) {
  // Everything is checked before the campaign directory is touched.
  eval::Plan plan = eval::read_plan(o.plan);
  if (o.stop_on_success == "on") plan.stop_on_success = true;
  if (o.stop_on_success == "off") plan.stop_on_success = false;
  eval::CampaignOptions co;
  co.out = o.out;
  co.workers = o.workers;
  co.resume = o.resume;
  co.force = o.force;
  co.shard = eval::parse_shard(o.shard);
  co.human_label = o.label == "human";
  co.binary = self_binary();
  co.code_commit = kCodeDigest;
  co.live_progress = ::isatty(STDERR_FILENO) && !co.human_label;
  co.references_sha256 = prepare_references(plan);
  const auto r = eval::run_campaign(plan, co, std::cerr);
  std::cerr << "eval: " << r.finished << " trials finished now, " << r.already_done << " before; "
            << r.successes << " successes in the ledger";
  if (r.faults) std::cerr << "; " << r.faults << " faults (see trials/<key>/run.log)";
  std::cerr << "\n";
  std::cout << (fs::path(o.out) / "ledger.sqlite").string() << "\n";
}

void run_report(const std::string& dir) {
  const auto ledger = eval::Ledger::open(dir);
  const auto id = ledger.identity();
  if (!id) throw eval::LedgerError(dir + " holds no campaign (no identity in its ledger)");
  const std::string title =
      id->plan.is_object() && id->plan.contains("name") && id->plan["name"].is_string()
          ? id->plan["name"].get<std::string>()
          : "campaign";
  eval::write_report(dir, title, ledger.records());
  for (const char* f : {"summary.csv", "summary.json", "report.md", "report.html"})
    std::cout << (fs::path(dir) / f).string() << "\n";
}

}  // namespace

void add_eval_commands(CLI::App& app) {
  auto o = std::make_shared<EvalOptions>();
  auto* ev = app.add_subcommand("eval", "Run an evaluation campaign from a plan (docs/eval.md)");
  ev->add_option("plan", o->plan, "The plan (JSON)");
  ev->add_option("--out", o->out, "The campaign directory (ledger.sqlite, trials/)");
  ev->add_option("--workers", o->workers, "Episodes in parallel (default: one per core)")
      ->check(CLI::NonNegativeNumber);
  ev->add_flag("--resume", o->resume, "Continue the campaign in --out: finished trials are kept");
  ev->add_flag("--force", o->force, "Resume although the plan, references or code changed");
  ev->add_option("--shard", o->shard,
                 "I/N: run slice I (0-based) of N; auto: from SLURM_ARRAY_TASK_ID / "
                 "SLURM_ARRAY_TASK_COUNT or JOB_COMPLETION_INDEX")
      ->capture_default_str();
  ev->add_option("--label", o->label,
                 "auto (the simulator's check) or human (reset and label each trial)")
      ->check(CLI::IsMember({"auto", "human"}))
      ->capture_default_str();
  ev->add_option("--stop-on-success", o->stop_on_success,
                 "on/off: end a trial when the check passes (default: the plan's, on)")
      ->check(CLI::IsMember({"on", "off"}));
  auto merge_dirs = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>();
  auto* merge = ev->add_subcommand("merge", "Combine shard campaigns into one ledger");
  merge->add_option("dirs", *merge_dirs, "Shard campaign directories")->required();
  merge->add_option("--out", *merge_out, "The merged campaign directory")->required();
  ev->require_subcommand(0, 1);
  merge->callback([merge_dirs, merge_out] {
    std::vector<fs::path> dirs(merge_dirs->begin(), merge_dirs->end());
    std::error_code ec;
    fs::create_directories(*merge_out, ec);
    auto ledger = eval::Ledger::open(*merge_out);
    ledger.merge_from(dirs);
    std::cout << (fs::path(*merge_out) / "ledger.sqlite").string() << "\n";
  });
  ev->callback([o, merge] {
    if (merge->parsed()) return;
    if (o->plan.empty()) throw agent::ConfigError("plan", "eval needs a plan file");
    if (o->out.empty()) throw agent::ConfigError("--out", "eval needs a campaign directory");
    run_eval(*o);
  });
  auto dir = std::make_shared<std::string>();
  auto* rep = app.add_subcommand("report", "Summarize a campaign: CSV, JSON, Markdown, HTML");
  rep->add_option("dir", *dir, "The campaign directory")->required();
  rep->callback([dir] { run_report(*dir); });
}

}  // namespace gptpolicy::cli
