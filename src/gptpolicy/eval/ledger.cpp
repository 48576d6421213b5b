#include "gptpolicy/eval/ledger.hpp"

#include <sqlite3.h>

#include <map>
#include <set>
#include <utility>

namespace gptpolicy::eval {

using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr int kBusyTimeoutMs = 30000;
constexpr int kSchemaVersion = 1;

const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS campaign (
  id INTEGER PRIMARY KEY CHECK (id = 1),
  plan_sha256 TEXT NOT NULL,
  code_commit TEXT NOT NULL,
  references_sha256 TEXT NOT NULL,
  plan TEXT NOT NULL,
  shard TEXT NOT NULL,
  updated_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS trials (
  key TEXT PRIMARY KEY,
  idx INTEGER NOT NULL,
  task TEXT NOT NULL,
  condition TEXT NOT NULL,
  policy TEXT NOT NULL,
  model TEXT NOT NULL,
  repetition INTEGER NOT NULL,
  seed INTEGER NOT NULL,
  plan_sha256 TEXT NOT NULL,
  code_commit TEXT NOT NULL,
  references_sha256 TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('pending', 'running', 'finished')),
  attempts INTEGER NOT NULL DEFAULT 0,
  outcome TEXT,
  metrics TEXT,
  run_dir TEXT NOT NULL DEFAULT '',
  created_at TEXT NOT NULL,
  started_at TEXT,
  finished_at TEXT
);
CREATE INDEX IF NOT EXISTS trials_state ON trials (state, idx);
)sql";

const char* kNow = "strftime('%Y-%m-%dT%H:%M:%fZ', 'now')";

[[noreturn]] void fail(sqlite3* db, const std::string& what) {
  throw LedgerError("ledger: " + what + ": " + (db ? sqlite3_errmsg(db) : "out of memory"));
}

void exec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string why = err ? err : sqlite3_errmsg(db);
    sqlite3_free(err);
    throw LedgerError("ledger: " + why);
  }
}

// One prepared statement, finalized on every path.
class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) : db_(db) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK)
      fail(db, "cannot prepare \"" + sql + "\"");
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bind(int i, const std::string& s) {
    check(sqlite3_bind_text(stmt_, i, s.data(), static_cast<int>(s.size()), SQLITE_TRANSIENT));
    return *this;
  }
  Statement& bind(int i, long long n) {
    check(sqlite3_bind_int64(stmt_, i, n));
    return *this;
  }
  Statement& bind_null(int i) {
    check(sqlite3_bind_null(stmt_, i));
    return *this;
  }
  //! True while a row is available.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, "step");
  }
  void run() {
    while (step()) {
    }
  }
  //! Ready for the next bindings.
  void reset() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  std::string text(int col) const {
    const auto* p = sqlite3_column_text(stmt_, col);
    return p ? std::string(reinterpret_cast<const char*>(p),
                           static_cast<std::size_t>(sqlite3_column_bytes(stmt_, col)))
             : std::string();
  }
  bool is_null(int col) const { return sqlite3_column_type(stmt_, col) == SQLITE_NULL; }
  long long integer(int col) const { return sqlite3_column_int64(stmt_, col); }

 private:
  void check(int rc) {
    if (rc != SQLITE_OK) fail(db_, "bind");
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// BEGIN IMMEDIATE ... COMMIT; rolled back unless committed.
class Transaction {
 public:
  explicit Transaction(sqlite3* db) : db_(db) { exec(db_, "BEGIN IMMEDIATE"); }
  ~Transaction() {
    if (!done_) sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
  void commit() {
    exec(db_, "COMMIT");
    done_ = true;
  }

 private:
  sqlite3* db_;
  bool done_ = false;
};

TrialRecord::State state_from(const std::string& s) {
  if (s == "running") return TrialRecord::State::running;
  if (s == "finished") return TrialRecord::State::finished;
  return TrialRecord::State::pending;
}

const char* kRecordColumns =
    "key, idx, task, condition, policy, model, repetition, seed, state, attempts, metrics, "
    "run_dir";

TrialRecord record_from(const Statement& s) {
  TrialRecord r;
  r.trial.index = static_cast<int>(s.integer(1));
  r.trial.task = s.text(2);
  r.trial.condition = s.text(3);
  r.trial.policy = s.text(4);
  r.model = s.text(5);
  r.trial.repetition = static_cast<int>(s.integer(6));
  r.trial.seed = static_cast<unsigned>(s.integer(7));
  r.state = state_from(s.text(8));
  r.attempts = static_cast<int>(s.integer(9));
  if (r.state == TrialRecord::State::finished)
    r.metrics =
        TrialMetrics::from_json(s.is_null(10) ? json() : json::parse(s.text(10), nullptr, false));
  r.run_dir = s.text(11);
  return r;
}

std::optional<CampaignIdentity> read_identity(sqlite3* db) {
  Statement s(db,
              "SELECT plan_sha256, code_commit, references_sha256, plan, shard FROM campaign "
              "WHERE id = 1");
  if (!s.step()) return std::nullopt;
  CampaignIdentity id;
  id.plan_sha256 = s.text(0);
  id.code_commit = s.text(1);
  id.references_sha256 = s.text(2);
  id.plan = json::parse(s.text(3), nullptr, false);
  if (id.plan.is_discarded()) id.plan = nullptr;
  id.shard = s.text(4);
  return id;
}

sqlite3* open_db(const fs::path& file, int flags) {
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, flags, nullptr) != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw LedgerError("ledger: cannot open " + file.string() + ": " + why);
  }
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  sqlite3_extended_result_codes(db, 1);
  return db;
}

}  // namespace

json CampaignIdentity::to_json() const {
  return {{"plan_sha256", plan_sha256},
          {"code_commit", code_commit},
          {"references_sha256", references_sha256},
          {"plan", plan},
          {"shard", shard}};
}

Ledger Ledger::open(const fs::path& campaign_dir) {
  std::error_code ec;
  fs::create_directories(campaign_dir, ec);
  if (ec) throw LedgerError("ledger: cannot create " + campaign_dir.string() + ": " + ec.message());
  sqlite3* db = open_db(campaign_dir / "ledger.sqlite",
                        SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX);
  Ledger ledger(db);
  // WAL survives a kill at any moment; FULL syncs each commit, so a power loss keeps it too.
  exec(db, "PRAGMA journal_mode=WAL");
  exec(db, "PRAGMA synchronous=FULL");
  exec(db, "PRAGMA foreign_keys=ON");
  {
    Statement v(db, "PRAGMA user_version");
    const long long version = v.step() ? v.integer(0) : 0;
    if (version > kSchemaVersion)
      throw LedgerError("ledger: " + (campaign_dir / "ledger.sqlite").string() +
                        " has schema version " + std::to_string(version) + ", newer than " +
                        std::to_string(kSchemaVersion));
  }
  Transaction t(db);
  exec(db, kSchema);
  exec(db, "PRAGMA user_version=" + std::to_string(kSchemaVersion));
  t.commit();
  return ledger;
}

Ledger::Ledger(sqlite3* db) : db_(db) {}

Ledger::~Ledger() {
  if (db_) sqlite3_close_v2(db_);
}

Ledger::Ledger(Ledger&& o) noexcept : db_(std::exchange(o.db_, nullptr)) {}

Ledger& Ledger::operator=(Ledger&& o) noexcept {
  if (this != &o) {
    if (db_) sqlite3_close_v2(db_);
    db_ = std::exchange(o.db_, nullptr);
  }
  return *this;
}

std::optional<CampaignIdentity> Ledger::identity() const { return read_identity(db_); }

void Ledger::set_identity(const CampaignIdentity& id) {
  Statement s(db_, std::string("INSERT OR REPLACE INTO campaign (id, plan_sha256, code_commit, "
                               "references_sha256, plan, shard, updated_at) VALUES "
                               "(1, ?, ?, ?, ?, ?, ") +
                       kNow + ")");
  s.bind(1, id.plan_sha256)
      .bind(2, id.code_commit)
      .bind(3, id.references_sha256)
      .bind(4, id.plan.dump(-1, ' ', false, json::error_handler_t::replace))
      .bind(5, id.shard);
  s.run();
}

void Ledger::add_trials(const std::vector<Trial>& trials, const Plan& plan) {
  std::map<std::string, std::string> models;
  for (const auto& p : plan.policies) models[p.id] = p.model.value_or("");
  const auto id = identity();
  Transaction t(db_);
  Statement s(db_, std::string("INSERT OR IGNORE INTO trials (key, idx, task, condition, policy, "
                               "model, repetition, seed, plan_sha256, code_commit, "
                               "references_sha256, state, created_at) VALUES "
                               "(?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 'pending', ") +
                       kNow + ")");
  for (const auto& trial : trials) {
    s.bind(1, trial.key())
        .bind(2, static_cast<long long>(trial.index))
        .bind(3, trial.task)
        .bind(4, trial.condition)
        .bind(5, trial.policy)
        .bind(6, models.count(trial.policy) ? models[trial.policy] : std::string())
        .bind(7, static_cast<long long>(trial.repetition))
        .bind(8, static_cast<long long>(trial.seed))
        .bind(9, plan.sha256)
        .bind(10, id ? id->code_commit : std::string())
        .bind(11, id ? id->references_sha256 : std::string());
    s.run();
    s.reset();
  }
  t.commit();
}

int Ledger::requeue_running() {
  Transaction t(db_);
  exec(db_, "UPDATE trials SET state = 'pending', started_at = NULL WHERE state = 'running'");
  const int n = sqlite3_changes(db_);
  t.commit();
  return n;
}

bool Ledger::claim(const std::string& key, const std::string& run_dir) {
  Transaction t(db_);
  Statement s(db_, std::string("UPDATE trials SET state = 'running', attempts = attempts + 1, "
                               "run_dir = ?, started_at = ") +
                       kNow + " WHERE key = ? AND state = 'pending'");
  s.bind(1, run_dir).bind(2, key);
  s.run();
  const bool claimed = sqlite3_changes(db_) == 1;
  if (claimed) t.commit();
  return claimed;
}

bool Ledger::finish(const std::string& key, const TrialMetrics& metrics) {
  Transaction t(db_);
  Statement s(db_, std::string("UPDATE trials SET state = 'finished', outcome = ?, metrics = ?, "
                               "finished_at = ") +
                       kNow + " WHERE key = ? AND state = 'running'");
  s.bind(1, metrics.outcome)
      .bind(2, metrics.to_json().dump(-1, ' ', false, json::error_handler_t::replace))
      .bind(3, key);
  s.run();
  // Not running (finished already, or never claimed): nothing is written.
  const bool finished = sqlite3_changes(db_) == 1;
  if (finished) t.commit();
  return finished;
}

bool Ledger::release(const std::string& key) {
  Transaction t(db_);
  Statement s(db_,
              "UPDATE trials SET state = 'pending', started_at = NULL WHERE key = ? AND state = "
              "'running'");
  s.bind(1, key);
  s.run();
  const bool released = sqlite3_changes(db_) == 1;
  if (released) t.commit();
  return released;
}

std::vector<TrialRecord> Ledger::records() const {
  Statement s(db_, std::string("SELECT ") + kRecordColumns + " FROM trials ORDER BY idx, key");
  std::vector<TrialRecord> out;
  while (s.step()) out.push_back(record_from(s));
  return out;
}

std::vector<TrialRecord> Ledger::pending() const {
  Statement s(db_, std::string("SELECT ") + kRecordColumns +
                       " FROM trials WHERE state = 'pending' ORDER BY idx, key");
  std::vector<TrialRecord> out;
  while (s.step()) out.push_back(record_from(s));
  return out;
}

void Ledger::merge_from(const std::vector<fs::path>& campaign_dirs) {
  const char* file = sqlite3_db_filename(db_, "main");
  const fs::path here = file && *file ? fs::path(file).parent_path() : fs::current_path();
  auto mine = identity();
  // Which input finished each trial, to name both when a trial was finished twice.
  std::map<std::string, std::string> finished_by;
  {
    Statement s(db_, "SELECT key FROM trials WHERE state = 'finished'");
    while (s.step()) finished_by[s.text(0)] = here.string();
  }
  Transaction t(db_);
  for (const auto& dir : campaign_dirs) {
    const fs::path path = dir / "ledger.sqlite";
    if (!fs::exists(path)) throw LedgerError("ledger: " + path.string() + " does not exist");
    sqlite3* raw = open_db(path, SQLITE_OPEN_READONLY | SQLITE_OPEN_FULLMUTEX);
    Ledger input(raw);
    const auto theirs = input.identity();
    if (!theirs)
      throw LedgerError("ledger: " + path.string() + " has no campaign identity (not a campaign)");
    if (!mine) {
      CampaignIdentity adopted = *theirs;
      adopted.shard = "0/1";
      set_identity(adopted);
      mine = adopted;
    } else if (mine->plan_sha256 != theirs->plan_sha256) {
      throw LedgerError("ledger: cannot merge " + dir.string() + ": its plan (sha256 " +
                        theirs->plan_sha256 + ") differs from this campaign's (sha256 " +
                        mine->plan_sha256 + ")");
    }
    // Run directories stay where they are: their paths become relative to this campaign.
    std::error_code ec;
    const fs::path base = fs::weakly_canonical(dir, ec);
    const fs::path target = fs::weakly_canonical(here, ec);
    Statement rows(
        raw,
        "SELECT key, idx, task, condition, policy, model, repetition, seed, "
        "plan_sha256, code_commit, references_sha256, state, attempts, outcome, "
        "metrics, run_dir, created_at, started_at, finished_at FROM trials ORDER BY idx");
    Statement add(db_,
                  "INSERT OR IGNORE INTO trials (key, idx, task, condition, policy, model, "
                  "repetition, seed, plan_sha256, code_commit, references_sha256, state, "
                  "created_at) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 'pending', ?)");
    Statement done(db_,
                   "UPDATE trials SET state = 'finished', attempts = ?, outcome = ?, metrics = ?, "
                   "run_dir = ?, started_at = ?, finished_at = ? WHERE key = ?");
    while (rows.step()) {
      const std::string key = rows.text(0);
      add.bind(1, key);
      for (int col = 1; col <= 10; ++col) {
        if (col == 1 || col == 6 || col == 7)
          add.bind(col + 1, rows.integer(col));
        else
          add.bind(col + 1, rows.text(col));
      }
      add.bind(12, rows.text(16));
      add.run();
      add.reset();
      if (rows.text(11) != "finished") continue;
      if (const auto it = finished_by.find(key); it != finished_by.end())
        throw LedgerError("ledger: trial " + key + " is finished in both " + it->second + " and " +
                          dir.string() + "; refusing to count it twice");
      finished_by[key] = dir.string();
      const std::string run_dir = rows.text(15);
      const fs::path moved = run_dir.empty()
                                 ? fs::path()
                                 : (base / run_dir).lexically_normal().lexically_relative(target);
      done.bind(1, rows.integer(12));
      rows.is_null(13) ? done.bind_null(2) : done.bind(2, rows.text(13));
      rows.is_null(14) ? done.bind_null(3) : done.bind(3, rows.text(14));
      done.bind(4, moved.string());
      rows.is_null(17) ? done.bind_null(5) : done.bind(5, rows.text(17));
      rows.is_null(18) ? done.bind_null(6) : done.bind(6, rows.text(18));
      done.bind(7, key);
      done.run();
      done.reset();
    }
  }
  t.commit();
}

}  // namespace gptpolicy::eval
