// Running a campaign (issue 15): the plan's trials (or one shard's) as `gptpolicy run` child
// processes, N at a time, each in its own run directory, recorded in the ledger. A campaign
// killed at any moment resumes with --resume: finished trials stay, the rest run again.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>

#include "gptpolicy/eval/ledger.hpp"
#include "gptpolicy/eval/plan.hpp"
#include "gptpolicy/eval/trial.hpp"

namespace gptpolicy::eval {

struct CampaignOptions {
  std::filesystem::path out;     //!< the campaign directory (ledger.sqlite, trials/<key>/)
  int workers = 0;               //!< parallel episodes; 0: one per core
  bool resume = false;           //!< continue the campaign in `out`
  bool force = false;            //!< resume although the plan, references or code changed
  Shard shard{};                 //!< the slice of the plan this process runs
  bool human_label = false;      //!< ask the operator to reset before and label after each trial
  std::filesystem::path binary;  //!< the gptpolicy executable the workers run
  std::string code_commit;       //!< what built the binary (part of the campaign's identity)
  //! The identity of the references the trials use (task reference cache keys), by the CLI.
  std::string references_sha256;
  bool live_progress = false;  //!< redraw one status line in place (progress is a terminal)
  int max_attempts = 2;  //!< a worker that dies before its run is complete is retried this often
};

struct CampaignResult {
  int trials = 0;        //!< in this shard
  int already_done = 0;  //!< finished before this process started (resume)
  int finished = 0;      //!< finished by this process
  int successes = 0;     //!< of all finished trials in the ledger
  int faults = 0;        //!< trials that ended with no readable run directory
};

//! Everything checked before anything is written: a refusal throws PlanError / LedgerError
//! with the reason (out exists without --resume, a resume with another plan, ...).
CampaignResult run_campaign(const Plan& plan, const CampaignOptions& options,
                            std::ostream& progress);

//! The `gptpolicy run` arguments of one trial (without the binary), for tests and --dry-run.
std::vector<std::string> trial_arguments(const Plan& plan, const Trial& trial,
                                         const std::filesystem::path& run_dir, bool human_label);

}  // namespace gptpolicy::eval
