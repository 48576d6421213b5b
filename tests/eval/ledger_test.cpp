// The ledger on a real SQLite file: exactly-once finishing across connections and processes, a
// SIGKILL mid-transaction, reopening after kill -9, and merging shard ledgers.
#include "gptpolicy/eval/ledger.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <set>

#include "support/temp_dir.hpp"

namespace gptpolicy::eval {
namespace {

namespace fs = std::filesystem;
using State = TrialRecord::State;

Plan plan(int repetitions = 2) {
  return parse_plan(R"({"name": "L",
    "tasks": [{"id": "arrange_t_shape", "conditions": ["none", "goal_image"]}],
    "policies": [{"id": "oracle", "policy": "scripted"},
                 {"id": "gpt", "policy": "anthropic", "model": "claude-x"}],
    "repetitions": )" + std::to_string(repetitions) +
                        R"(, "seed": 3, "max_decisions": 5})",
                    "l.json");
}

CampaignIdentity identity_of(const Plan& p) {
  CampaignIdentity id;
  id.plan_sha256 = p.sha256;
  id.code_commit = "abc123";
  id.references_sha256 = "ref456";
  id.plan = p.source;
  return id;
}

TrialMetrics metrics(const std::string& outcome, int decisions) {
  TrialMetrics m;
  m.outcome = outcome;
  m.outcome_source = "simulator";
  m.model_outcome = "done";
  m.decisions = decisions;
  return m;
}

// A campaign directory with the plan's trials added.
Ledger fresh_ledger(const fs::path& dir, const Plan& p) {
  fs::remove_all(dir);
  Ledger l = Ledger::open(dir);
  l.set_identity(identity_of(p));
  l.add_trials(enumerate_trials(p), p);
  return l;
}

// A query on the file through its own connection, for checks independent of the Ledger class.
std::string query(const fs::path& dir, const std::string& sql) {
  sqlite3* db = nullptr;
  EXPECT_EQ(sqlite3_open_v2((dir / "ledger.sqlite").c_str(), &db, SQLITE_OPEN_READONLY, nullptr),
            SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
  std::string out;
  while (sqlite3_step(s) == SQLITE_ROW) {
    for (int c = 0; c < sqlite3_column_count(s); ++c) {
      const auto* t = sqlite3_column_text(s, c);
      out += (c ? "|" : "") + std::string(t ? reinterpret_cast<const char*>(t) : "NULL");
    }
    out += "\n";
  }
  sqlite3_finalize(s);
  sqlite3_close(db);
  return out;
}

TEST(Ledger, StoresTheTrialsWithTheirIdentity) {
  const auto dir = test::fresh_temp_dir("ledger_rows");
  const Plan p = plan();
  Ledger l = fresh_ledger(dir, p);
  EXPECT_EQ(query(dir, "PRAGMA journal_mode"), "wal\n");
  const auto trials = enumerate_trials(p);
  const auto records = l.records();
  ASSERT_EQ(records.size(), trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    EXPECT_EQ(records[i].trial.key(), trials[i].key());
    EXPECT_EQ(records[i].trial.seed, trials[i].seed);
    EXPECT_EQ(records[i].trial.repetition, trials[i].repetition);
    EXPECT_EQ(records[i].state, State::pending);
    EXPECT_EQ(records[i].model, trials[i].policy == "gpt" ? "claude-x" : "");
  }
  EXPECT_EQ(
      query(dir,
            "SELECT task, condition, policy, model, repetition, seed, plan_sha256, "
            "code_commit, references_sha256, state, attempts FROM trials WHERE key = "
            "'arrange_t_shape.goal_image.gpt.r1'"),
      "arrange_t_shape|goal_image|gpt|claude-x|1|4|" + p.sha256 + "|abc123|ref456|pending|0\n");
  // Adding again keeps the rows (and their state).
  ASSERT_TRUE(l.claim(trials[0].key(), "trials/" + trials[0].key()));
  l.add_trials(trials, p);
  EXPECT_EQ(l.records().size(), trials.size());
  EXPECT_EQ(l.records()[0].state, State::running);
  const auto id = l.identity();
  ASSERT_TRUE(id);
  EXPECT_EQ(id->plan_sha256, p.sha256);
  EXPECT_EQ(id->plan, p.source);
  EXPECT_EQ(id->shard, "0/1");
  fs::remove_all(dir);
}

TEST(Ledger, ClaimFinishReleaseMoveStatesOnce) {
  const auto dir = test::fresh_temp_dir("ledger_states");
  Ledger l = fresh_ledger(dir, plan());
  const std::string k = "arrange_t_shape.none.oracle.r0";
  EXPECT_FALSE(l.finish(k, metrics("success", 3))) << "finished without a claim";
  EXPECT_FALSE(l.release(k));
  ASSERT_TRUE(l.claim(k, "trials/a"));
  EXPECT_FALSE(l.claim(k, "trials/b")) << "claimed twice";
  ASSERT_TRUE(l.release(k));
  ASSERT_TRUE(l.claim(k, "trials/c"));
  ASSERT_TRUE(l.finish(k, metrics("success", 3)));
  EXPECT_FALSE(l.finish(k, metrics("failure", 9)));
  EXPECT_FALSE(l.claim(k, "trials/d"));
  EXPECT_EQ(l.requeue_running(), 0);
  const auto r = l.records()[0];
  EXPECT_EQ(r.state, State::finished);
  EXPECT_EQ(r.attempts, 2);
  EXPECT_EQ(r.run_dir, "trials/c");
  ASSERT_TRUE(r.metrics);
  EXPECT_EQ(r.metrics->outcome, "success");
  EXPECT_EQ(r.metrics->decisions, 3);
  EXPECT_EQ(query(dir,
                  "SELECT outcome, json_extract(metrics, '$.decisions') FROM trials WHERE "
                  "key = '" +
                      k + "'"),
            "success|3\n");
  EXPECT_EQ(l.pending().size(), l.records().size() - 1);
  EXPECT_FALSE(l.claim("no.such.key.r0", "x"));
  fs::remove_all(dir);
}

TEST(Ledger, TwoConnectionsFinishATrialOnce) {
  const auto dir = test::fresh_temp_dir("ledger_two");
  const Plan p = plan();
  { fresh_ledger(dir, p); }
  Ledger a = Ledger::open(dir);
  Ledger b = Ledger::open(dir);
  const std::string k = "arrange_t_shape.goal_image.gpt.r1";
  ASSERT_TRUE(a.claim(k, "trials/x"));
  EXPECT_FALSE(b.claim(k, "trials/y"));
  EXPECT_TRUE(b.finish(k, metrics("failure", 5)));
  EXPECT_FALSE(a.finish(k, metrics("success", 1)));
  EXPECT_EQ(query(dir, "SELECT state, outcome, attempts FROM trials WHERE key = '" + k + "'"),
            "finished|failure|1\n");
  for (const auto& r : a.records())
    if (r.trial.key() == k) {
      EXPECT_EQ(r.metrics.value().decisions, 5);
    }
  fs::remove_all(dir);
}

TEST(Ledger, KilledMidTransactionThenRequeued) {
  const auto dir = test::fresh_temp_dir("ledger_kill");
  const Plan p = plan();
  const auto trials = enumerate_trials(p);
  {
    Ledger l = fresh_ledger(dir, p);
    ASSERT_TRUE(l.claim(trials[0].key(), "trials/0"));
    ASSERT_TRUE(l.finish(trials[0].key(), metrics("success", 2)));
  }
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // The worker: claims a trial, then is inside the transaction that finishes it when killed.
    ::close(ready[0]);
    try {
      Ledger l = Ledger::open(dir);
      if (!l.claim(trials[1].key(), "trials/1")) ::_exit(2);
      sqlite3* db = nullptr;
      if (sqlite3_open((dir / "ledger.sqlite").c_str(), &db) != SQLITE_OK) ::_exit(3);
      const std::string sql =
          "BEGIN IMMEDIATE; UPDATE trials SET state = 'finished', outcome = 'success' WHERE key "
          "= '" +
          trials[1].key() + "' AND state = 'running'";
      if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr) != SQLITE_OK) ::_exit(4);
      if (::write(ready[1], "x", 1) != 1) ::_exit(5);
      for (;;) ::pause();
    } catch (...) {
      ::_exit(6);
    }
  }
  ::close(ready[1]);
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1) << "the child did not reach its transaction";
  ::close(ready[0]);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status));

  Ledger l = Ledger::open(dir);
  auto records = l.records();
  EXPECT_EQ(records[0].state, State::finished);
  EXPECT_EQ(records[0].metrics.value().decisions, 2);
  EXPECT_EQ(records[1].state, State::running) << "the uncommitted finish was kept";
  EXPECT_EQ(l.requeue_running(), 1);
  records = l.records();
  EXPECT_EQ(records[1].state, State::pending);
  EXPECT_EQ(records[1].attempts, 1);
  EXPECT_EQ(records[0].state, State::finished);
  // The trial runs again and is counted once.
  ASSERT_TRUE(l.claim(trials[1].key(), "trials/1b"));
  ASSERT_TRUE(l.finish(trials[1].key(), metrics("failure", 4)));
  EXPECT_EQ(query(dir, "SELECT count(*) FROM trials WHERE state = 'finished'"), "2\n");
  fs::remove_all(dir);
}

TEST(Ledger, ReopenAfterKillNineKeepsEveryCommit) {
  const auto dir = test::fresh_temp_dir("ledger_kill9");
  const Plan p = plan(3);
  const auto trials = enumerate_trials(p);
  { fresh_ledger(dir, p); }
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    try {
      Ledger l = Ledger::open(dir);
      for (std::size_t i = 0; i < trials.size(); i += 2) {
        if (!l.claim(trials[i].key(), "trials/" + trials[i].key())) ::_exit(2);
        if (!l.finish(trials[i].key(), metrics("success", static_cast<int>(i)))) ::_exit(3);
      }
      if (!l.claim(trials[1].key(), "trials/x")) ::_exit(4);
      // The connection still open, no checkpoint: the WAL holds the commits.
      ::raise(SIGKILL);
    } catch (...) {
      ::_exit(5);
    }
    ::_exit(6);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << status;
  EXPECT_TRUE(fs::exists(dir / "ledger.sqlite-wal"));
  Ledger l = Ledger::open(dir);
  const auto records = l.records();
  ASSERT_EQ(records.size(), trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    if (i % 2 == 0) {
      EXPECT_EQ(records[i].state, State::finished) << i;
      EXPECT_EQ(records[i].metrics.value().decisions, static_cast<int>(i));
    } else {
      EXPECT_EQ(records[i].state, i == 1 ? State::running : State::pending) << i;
    }
  }
  EXPECT_EQ(l.requeue_running(), 1);
  fs::remove_all(dir);
}

// Shard I of N of the plan in DIR, with `finish` trials of it finished.
void shard_campaign(const fs::path& dir, const Plan& p, Shard s) {
  fs::remove_all(dir);
  Ledger l = Ledger::open(dir);
  CampaignIdentity id = identity_of(p);
  id.shard = std::to_string(s.index) + "/" + std::to_string(s.count);
  l.set_identity(id);
  const auto mine = shard_trials(enumerate_trials(p), s);
  l.add_trials(mine, p);
  for (const auto& t : mine) {
    ASSERT_TRUE(l.claim(t.key(), "trials/" + t.key()));
    ASSERT_TRUE(l.finish(t.key(), metrics(t.index % 3 ? "failure" : "success", t.index)));
  }
}

TEST(Ledger, MergesShardsOfOnePlan) {
  const auto root = test::fresh_temp_dir("ledger_merge");
  const Plan p = plan(3);
  shard_campaign(root / "s0", p, {0, 2});
  shard_campaign(root / "s1", p, {1, 2});
  Ledger merged = Ledger::open(root / "all");
  merged.merge_from({root / "s0", root / "s1"});
  const auto id = merged.identity();
  ASSERT_TRUE(id);
  EXPECT_EQ(id->plan_sha256, p.sha256);
  EXPECT_EQ(id->shard, "0/1");
  const auto trials = enumerate_trials(p);
  const auto records = merged.records();
  ASSERT_EQ(records.size(), trials.size());
  for (std::size_t i = 0; i < trials.size(); ++i) {
    EXPECT_EQ(records[i].trial.key(), trials[i].key());
    EXPECT_EQ(records[i].state, State::finished);
    EXPECT_EQ(records[i].metrics.value().decisions, static_cast<int>(i));
    EXPECT_EQ(records[i].metrics.value().outcome, i % 3 ? "failure" : "success");
    // The run directory, relative to the merged campaign, is the shard's.
    const std::string shard = i % 2 ? "s1" : "s0";
    EXPECT_EQ(records[i].run_dir, "../" + shard + "/trials/" + trials[i].key());
    EXPECT_EQ(fs::path(root / "all" / records[i].run_dir).lexically_normal(),
              (root / shard / "trials" / trials[i].key()).lexically_normal());
  }
  EXPECT_EQ(query(root / "all", "SELECT DISTINCT code_commit, references_sha256 FROM trials"),
            "abc123|ref456\n");
  fs::remove_all(root);
}

TEST(Ledger, RefusesAMismatchedPlan) {
  const auto root = test::fresh_temp_dir("ledger_mismatch");
  const Plan p = plan(2), q = plan(3);
  shard_campaign(root / "s0", p, {0, 2});
  shard_campaign(root / "s1", q, {1, 2});
  Ledger merged = Ledger::open(root / "all");
  try {
    merged.merge_from({root / "s0", root / "s1"});
    ADD_FAILURE() << "merged two plans";
  } catch (const LedgerError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.sha256), std::string::npos) << what;
    EXPECT_NE(what.find(q.sha256), std::string::npos) << what;
    EXPECT_NE(what.find((root / "s1").string()), std::string::npos) << what;
  }
  // Nothing of the refused merge was written.
  EXPECT_TRUE(merged.records().empty());
  EXPECT_FALSE(merged.identity());
  EXPECT_THROW(merged.merge_from({root / "missing"}), LedgerError);
  fs::remove_all(root);
}

TEST(Ledger, RefusesATrialFinishedTwice) {
  const auto root = test::fresh_temp_dir("ledger_twice");
  const Plan p = plan(2);
  shard_campaign(root / "s0", p, {0, 2});
  shard_campaign(root / "s0b", p, {0, 2});
  shard_campaign(root / "s1", p, {1, 2});
  Ledger merged = Ledger::open(root / "all");
  try {
    merged.merge_from({root / "s0", root / "s1", root / "s0b"});
    ADD_FAILURE() << "merged a trial twice";
  } catch (const LedgerError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("arrange_t_shape.none.oracle.r0"), std::string::npos) << what;
    EXPECT_NE(what.find((root / "s0").string() + " and " + (root / "s0b").string()),
              std::string::npos)
        << what;
  }
  EXPECT_TRUE(merged.records().empty());
  // A campaign merged into itself again would count its trials twice too.
  merged.merge_from({root / "s0", root / "s1"});
  EXPECT_EQ(merged.records().size(), enumerate_trials(p).size());
  EXPECT_THROW(merged.merge_from({root / "s1"}), LedgerError);
  fs::remove_all(root);
}

}  // namespace
}  // namespace gptpolicy::eval
