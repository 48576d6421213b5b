#include "gptpolicy/eval/trial.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <map>
#include <set>
#include <tuple>

namespace gptpolicy::eval {
namespace {

Plan plan(int repetitions) {
  return parse_plan(R"({"name": "T",
    "tasks": [{"id": "unscrew_bottle_cap", "conditions": ["none", "robot_video", "robot_video_action"]},
              {"id": "arrange_t_shape", "conditions": ["goal_image", "none"]}],
    "policies": [{"id": "a", "policy": "scripted"}, {"id": "b.1", "policy": "noop"}],
    "repetitions": )" + std::to_string(repetitions) +
                        R"(, "seed": 100, "max_decisions": 5})",
                    "t.json");
}

TEST(Trials, EveryCombinationOnceWithIndexSeedAndUniqueKey) {
  const auto trials = enumerate_trials(plan(4));
  ASSERT_EQ(trials.size(), 4u * (3 + 2) * 2);
  std::set<std::tuple<std::string, std::string, std::string, int>> seen;
  std::set<std::string> keys;
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const Trial& t = trials[i];
    EXPECT_EQ(t.index, static_cast<int>(i));
    EXPECT_EQ(t.seed, 100u + static_cast<unsigned>(t.repetition));
    EXPECT_TRUE(seen.insert({t.task, t.condition, t.policy, t.repetition}).second);
    EXPECT_TRUE(keys.insert(t.key()).second) << t.key();
    EXPECT_EQ(t.key().find('/'), std::string::npos);
  }
  EXPECT_EQ(trials[0].key(), "unscrew_bottle_cap.none.a.r0");
  EXPECT_EQ(trials[1].key(), "unscrew_bottle_cap.none.b.1.r0");
}

TEST(Trials, ConditionsRotateByRepetition) {
  const auto trials = enumerate_trials(plan(4));
  // The order of conditions each (repetition, task) sees, from the list itself.
  std::map<std::pair<int, std::string>, std::vector<std::string>> order;
  int last_rep = 0;
  for (const auto& t : trials) {
    EXPECT_GE(t.repetition, last_rep) << "repetitions are not in order";
    last_rep = t.repetition;
    auto& o = order[{t.repetition, t.task}];
    if (o.empty() || o.back() != t.condition) o.push_back(t.condition);
  }
  const std::vector<std::string> cap = {"none", "robot_video", "robot_video_action"};
  const std::vector<std::string> t_shape = {"goal_image", "none"};
  for (int r = 0; r < 4; ++r) {
    std::vector<std::string> want_cap, want_t;
    for (int i = 0; i < 3; ++i) want_cap.push_back(cap[(r + i) % 3]);
    for (int i = 0; i < 2; ++i) want_t.push_back(t_shape[(r + i) % 2]);
    EXPECT_EQ((order[{r, "unscrew_bottle_cap"}]), want_cap) << "repetition " << r;
    EXPECT_EQ((order[{r, "arrange_t_shape"}]), want_t) << "repetition " << r;
  }
  EXPECT_EQ((order[{1, "unscrew_bottle_cap"}].front()), "robot_video");
}

TEST(Trials, SameListEveryTime) {
  const auto a = enumerate_trials(plan(3));
  const auto b = enumerate_trials(plan(3));
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].key(), b[i].key());
    EXPECT_EQ(a[i].seed, b[i].seed);
  }
}

TEST(Shards, PartitionTheTrials) {
  const auto trials = enumerate_trials(plan(3));
  for (int count : {1, 2, 3, 7, 100}) {
    std::multiset<int> covered;
    for (int i = 0; i < count; ++i)
      for (const auto& t : shard_trials(trials, {i, count})) {
        EXPECT_EQ(t.index % count, i);
        covered.insert(t.index);
      }
    ASSERT_EQ(covered.size(), trials.size()) << count << " shards";
    for (const auto& t : trials) EXPECT_EQ(covered.count(t.index), 1u);
  }
}

void clear_env() {
  for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN",
                        "JOB_COMPLETION_INDEX", "GPTPOLICY_SHARD_COUNT"})
    ::unsetenv(v);
}

std::string shard_error(const std::string& text) {
  try {
    parse_shard(text);
  } catch (const PlanError& e) {
    return e.what();
  }
  return "";
}

TEST(Shards, ParsesIOverN) {
  clear_env();
  EXPECT_EQ(parse_shard("0/1"), (Shard{0, 1}));
  EXPECT_EQ(parse_shard("3/4"), (Shard{3, 4}));
  for (const std::string bad :
       {"4/4", "1/0", "-1/2", "1/", "/2", "1", "a/b", "1/2/3", " 1/2", "1/2 ", "", "99999999999/2"})
    EXPECT_NE(shard_error(bad).find("--shard"), std::string::npos) << bad;
}

TEST(Shards, AutoFromSlurmOrKubernetes) {
  clear_env();
  EXPECT_NE(shard_error("auto").find("SLURM_ARRAY_TASK_ID"), std::string::npos);
  ::setenv("SLURM_ARRAY_TASK_ID", "1", 1);
  EXPECT_NE(shard_error("auto").find("SLURM_ARRAY_TASK_COUNT"), std::string::npos);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "2", 1);
  EXPECT_EQ(parse_shard("auto"), (Shard{1, 2}));
  // --array=1-2: ids 1 and 2 are shards 0 and 1.
  ::setenv("SLURM_ARRAY_TASK_MIN", "1", 1);
  EXPECT_EQ(parse_shard("auto"), (Shard{0, 2}));
  ::setenv("SLURM_ARRAY_TASK_ID", "3", 1);
  EXPECT_NE(shard_error("auto").find("index must be 0 to 1"), std::string::npos);
  ::setenv("SLURM_ARRAY_TASK_ID", "x", 1);
  EXPECT_NE(shard_error("auto").find("SLURM_ARRAY_TASK_ID=\"x\""), std::string::npos);
  clear_env();
  ::setenv("JOB_COMPLETION_INDEX", "2", 1);
  EXPECT_NE(shard_error("auto").find("GPTPOLICY_SHARD_COUNT"), std::string::npos);
  ::setenv("GPTPOLICY_SHARD_COUNT", "3", 1);
  EXPECT_EQ(parse_shard("auto"), (Shard{2, 3}));
  clear_env();
}

}  // namespace
}  // namespace gptpolicy::eval
