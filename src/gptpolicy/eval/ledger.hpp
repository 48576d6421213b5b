// The campaign ledger (issue 15): SQLite in WAL mode in the campaign directory, one row per
// trial. Finishing a trial is one transaction that moves it from running to finished exactly
// once, so a campaign killed at any moment loses no finished trial and never counts one twice.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/eval/trial_record.hpp"

struct sqlite3;

namespace gptpolicy::eval {

class LedgerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! What a campaign is: a resume must match it (unless forced); a merge requires equal plans.
struct CampaignIdentity {
  std::string plan_sha256;
  std::string code_commit;       //!< the build's source digest or git commit
  std::string references_sha256; //!< of the prepared references the trials use
  nlohmann::json plan;           //!< the plan as read
  std::string shard = "0/1";
  nlohmann::json to_json() const;
};

class Ledger {
 public:
  //! Opens (creating) DIR/ledger.sqlite: WAL, a busy timeout, the schema. Throws LedgerError.
  static Ledger open(const std::filesystem::path& campaign_dir);
  ~Ledger();
  Ledger(Ledger&&) noexcept;
  Ledger& operator=(Ledger&&) noexcept;

  //! The stored identity, if any.
  std::optional<CampaignIdentity> identity() const;
  void set_identity(const CampaignIdentity& id);

  //! Adds a pending row for every trial not yet in the ledger (by key); existing rows stay.
  void add_trials(const std::vector<Trial>& trials, const Plan& plan);
  //! Running rows (a killed campaign's) become pending again; returns how many.
  int requeue_running();
  //! Marks a pending trial running (attempts + 1); false if it is not pending.
  bool claim(const std::string& key, const std::string& run_dir);
  //! Running -> finished with its metrics, in one transaction; false (and nothing written) if
  //! the row is not running (already finished: never counted twice).
  bool finish(const std::string& key, const TrialMetrics& metrics);
  //! Running -> pending (a worker died before its run directory was complete).
  bool release(const std::string& key);

  std::vector<TrialRecord> records() const;  //!< plan order
  std::vector<TrialRecord> pending() const;

  //! Copies the finished rows of other ledgers into this one (same plan_sha256, else throws
  //! naming the mismatch); a trial finished in two shards is refused.
  void merge_from(const std::vector<std::filesystem::path>& campaign_dirs);

 private:
  explicit Ledger(sqlite3* db);
  sqlite3* db_ = nullptr;
};

}  // namespace gptpolicy::eval
