#include "gptpolicy/context/history.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::context {
namespace {

Conversation episode(int steps) {
  Conversation c;
  Turn refs;
  refs.blocks = {Block::make_text("goal", true),
                 Block::make_image({1}, "goal_top", "goal", "top", true)};
  c.turns.push_back(refs);
  for (int s = 0; s < steps; ++s) {
    Turn obs;
    obs.blocks = {Block::make_text("obs " + std::to_string(s)),
                  Block::make_image({2}, "live_top", "live", "top")};
    c.turns.push_back(obs);
    Turn a;
    a.role = Turn::Role::assistant;
    a.blocks = {Block::make_text(R"({"name": "move_to", "arguments": {}})")};
    c.turns.push_back(a);
    Turn t;
    t.role = Turn::Role::tool;
    t.blocks = {Block::make_text(s % 2
                                     ? R"({"status": "rejected", "reason": "motion_not_executed"})"
                                     : R"({"status": "executed"})")};
    c.turns.push_back(t);
  }
  Turn last;
  last.blocks = {Block::make_text("obs now"), Block::make_image({3}, "live_top", "live", "top")};
  c.turns.push_back(last);
  return c;
}

int images(const Conversation& c, bool pinned) {
  int n = 0;
  for (const auto& t : c.turns)
    for (const auto& b : t.blocks) n += b.kind == Block::Kind::image && b.pinned == pinned;
  return n;
}

TEST(History, ParsesThePolicies) {
  EXPECT_EQ(to_string(parse_history_policy("live-window 4")), "live-window 4");
  EXPECT_EQ(to_string(parse_history_policy("summarize 6")), "summarize 6");
  EXPECT_EQ(to_string(parse_history_policy("stateless")), "stateless");
  EXPECT_THROW(parse_history_policy("live-window"), std::invalid_argument);
  EXPECT_THROW(parse_history_policy("forget"), std::invalid_argument);
}

TEST(History, FullKeepsEverything) {
  const auto c = episode(10);
  EXPECT_EQ(apply_history(c, parse_history_policy("full")).turns.size(), c.turns.size());
}

TEST(History, LiveWindowDropsOlderLiveImagesKeepsTheirTextAndPinsReferences) {
  const auto c = episode(10);
  const auto w = apply_history(c, parse_history_policy("live-window 3"));
  EXPECT_EQ(w.turns.size(), c.turns.size());
  EXPECT_EQ(images(w, false), 3);
  EXPECT_EQ(images(w, true), 1);
  EXPECT_EQ(w.turns[1].blocks[0].text, "obs 0");
}

TEST(History, SummarizeReplacesOlderExchangesWithWhatHappened) {
  const auto c = episode(10);
  const auto s = apply_history(c, parse_history_policy("summarize 3"));
  EXPECT_LT(s.turns.size(), c.turns.size());
  EXPECT_EQ(images(s, true), 1);
  const std::string& summary = s.turns[1].blocks[0].text;
  EXPECT_NE(summary.find("step 0: move_to -> executed"), std::string::npos) << summary;
  EXPECT_NE(summary.find("motion_not_executed"), std::string::npos);
  EXPECT_EQ(s.turns.back().blocks[0].text, "obs now");
  EXPECT_EQ(s.turns[2].role, Turn::Role::user);  // the kept part starts with an observation
}

TEST(History, StatelessSendsReferencesAndTheCurrentObservationOnly) {
  const auto s = apply_history(episode(10), parse_history_policy("stateless"));
  ASSERT_EQ(s.turns.size(), 2u);
  EXPECT_EQ(s.turns[1].blocks[0].text, "obs now");
}

TEST(History, SummarizeReadsAnyJsonTheModelWroteWithoutThrowing) {
  Conversation c = episode(6);
  // Replies whose "name" is not a string, and a tool result whose reason is not one.
  c.turns[2].blocks = {Block::make_text(R"({"name": 5, "arguments": []})")};
  c.turns[5].blocks = {Block::make_text(R"({"name": null})")};
  c.turns[3].blocks = {Block::make_text(R"({"status": 1, "reason": {"x": 1}})")};
  const auto s = apply_history(c, parse_history_policy("summarize 2"));
  const std::string summary = s.turns[1].blocks[0].text;
  EXPECT_NE(summary.find("step 0: (unparsed reply) -> ?"), std::string::npos) << summary;
  EXPECT_NE(summary.find("step 1: (unparsed reply)"), std::string::npos) << summary;
}

}  // namespace
}  // namespace gptpolicy::context
