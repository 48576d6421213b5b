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

TEST(History, ParsesTheBoundedPolicyAndItsBudget) {
  const auto p = parse_history_policy("bounded 5");
  EXPECT_EQ(p.kind, HistoryPolicy::Kind::bounded);
  EXPECT_EQ(p.live_images, 5);
  EXPECT_EQ(p.recent_turns, 5);
  EXPECT_EQ(p.token_budget, kDefaultTokenBudget);
  EXPECT_EQ(to_string(p), "bounded 5");
  EXPECT_EQ(parse_history_policy("bounded 4 9000").token_budget, 9000);
  EXPECT_EQ(to_string(parse_history_policy("bounded 4 9000")), "bounded 4 9000");
  EXPECT_EQ(parse_history_policy("bounded 4 0").token_budget, 0);
  EXPECT_THROW(parse_history_policy("bounded"), std::invalid_argument);
  EXPECT_THROW(parse_history_policy("bounded 4 -1"), std::invalid_argument);
  EXPECT_THROW(parse_history_policy("bounded 4 lots"), std::invalid_argument);
  EXPECT_THROW(parse_history_policy("full 4"), std::invalid_argument);
}

TEST(History, TheDefaultIsBoundedWithTheTokenBudgetAndRoundTrips) {
  const auto d = default_history_policy();
  EXPECT_EQ(d.kind, HistoryPolicy::Kind::bounded);
  EXPECT_EQ(d.live_images, 8);
  EXPECT_EQ(d.token_budget, kDefaultTokenBudget);
  EXPECT_LE(d.max_images, 100);
  const auto again = parse_history_policy(to_string(d));
  EXPECT_EQ(again.kind, d.kind);
  EXPECT_EQ(again.live_images, d.live_images);
  EXPECT_EQ(again.recent_turns, d.recent_turns);
  EXPECT_EQ(again.token_budget, d.token_budget);
}

// An episode whose images have a realistic size (640 x 480) and whose envelopes have some text.
Conversation sized_episode(int steps, int pinned_images) {
  Conversation c = episode(steps);
  for (int i = 1; i < pinned_images; ++i)
    c.turns[0].blocks.push_back(Block::make_image({1}, "image_" + std::to_string(i),
                                                  "demonstration", "top", true, 640, 480));
  for (auto& t : c.turns)
    for (auto& b : t.blocks) {
      if (b.kind == Block::Kind::image) b.width = 640, b.height = 480;
      if (t.role == Turn::Role::user && b.kind == Block::Kind::text && !b.pinned)
        b.text += std::string(2000, 'x');
    }
  return c;
}

TEST(History, BoundedSummarizesOldExchangesAndKeepsTheLastImageGroups) {
  const auto c = sized_episode(30, 1);
  const auto b = apply_history(c, parse_history_policy("bounded 4 0"));
  EXPECT_EQ(images(b, true), 1);
  EXPECT_EQ(images(b, false), 4);
  const std::string& summary = b.turns[1].blocks[0].text;
  EXPECT_NE(summary.find("Summary of earlier steps"), std::string::npos);
  EXPECT_NE(summary.find("motion_not_executed"), std::string::npos);
  EXPECT_EQ(b.turns.back().blocks[0].text.substr(0, 7), "obs now");
  // Four observations verbatim: the summary, then observation / reply / result exchanges.
  int observations = 0;
  for (size_t i = 2; i < b.turns.size(); ++i) observations += b.turns[i].role == Turn::Role::user;
  EXPECT_EQ(observations, 4);
}

TEST(History, BoundedDropsRecentImagesUntilTheRequestFitsItsBudget) {
  const auto c = sized_episode(30, 1);
  const int budget = 4000;
  HistoryReport report;
  const auto b =
      apply_history(c, parse_history_policy("bounded 8 " + std::to_string(budget)), &report);
  // Recomputed here: 410 + 425 tokens per 640 x 480 image is at most 425; text bytes / 4.
  long text = 0;
  int image_count = 0;
  for (const auto& t : b.turns)
    for (const auto& blk : t.blocks)
      blk.kind == Block::Kind::image ? ++image_count : text += static_cast<long>(blk.text.size());
  EXPECT_LE(text / 4 + 425L * image_count, budget);
  EXPECT_FALSE(report.over_budget);
  EXPECT_EQ(report.images, image_count);
  EXPECT_LT(images(b, false), 8);
  EXPECT_GE(images(b, false), 1);  // the current observation keeps its image
  EXPECT_EQ(images(b, true), 1);   // references are never dropped for the budget
}

TEST(History, BoundedSaysWhenTheReferencesAloneExceedTheBudget) {
  const auto c = sized_episode(10, 40);
  HistoryReport report;
  const auto b = apply_history(c, parse_history_policy("bounded 8 5000"), &report);
  EXPECT_TRUE(report.over_budget);
  EXPECT_EQ(images(b, true), 40);
  EXPECT_EQ(images(b, false), 1);
}

TEST(History, TheSummaryStaysBoundedHoweverLongTheEpisode) {
  const auto at = [](int steps) {
    return apply_history(episode(steps), parse_history_policy("summarize 2"))
        .turns[1]
        .blocks[0]
        .text;
  };
  const std::string s100 = at(100), s400 = at(400);
  // Four times the steps: a few more digits, not more lines.
  EXPECT_LE(s400.size(), s100.size() + 60) << s100 << "\n---\n" << s400;
  EXPECT_NE(s400.find("375 requests ("), std::string::npos) << s400;
  EXPECT_NE(s400.find("step 397: move_to"), std::string::npos) << s400;
}

TEST(History, TheSummaryCarriesEachStepsNote) {
  Conversation c = episode(4);
  c.turns[2].blocks = {Block::make_text(
      R"({"name": "move_to", "arguments": {"note": "approach the red block from above"}})")};
  Turn& native = c.turns[5];
  native.tool_name = "check_path";
  native.tool_arguments = R"({"note": "test a lower approach"})";
  const auto s = apply_history(c, parse_history_policy("summarize 1"));
  const std::string& summary = s.turns[1].blocks[0].text;
  EXPECT_NE(summary.find("step 0: move_to -> executed; note: approach the red block from above"),
            std::string::npos)
      << summary;
  EXPECT_NE(
      summary.find("step 1: check_path -> rejected (motion_not_executed); note: test a lower"),
      std::string::npos)
      << summary;
}

TEST(History, NoPolicySendsMoreThanAHundredImages) {
  for (const char* policy : {"full", "live-window 200", "summarize 200", "bounded 200 0"}) {
    HistoryReport report;
    const auto c = episode(150);
    const auto out = apply_history(c, parse_history_policy(policy), &report);
    EXPECT_EQ(images(out, true) + images(out, false), 100) << policy;
    EXPECT_EQ(report.images, 100) << policy;
    EXPECT_EQ(report.images_capped, 151 + 1 - 100) << policy;
    EXPECT_EQ(images(out, true), 1) << policy;  // live images go first
    // The current observation keeps its image; the oldest are the ones left out.
    EXPECT_EQ(out.turns.back().blocks.size(), 2u);
    EXPECT_EQ(out.turns.back().blocks[1].kind, Block::Kind::image);
  }
}

TEST(History, TheCapLeavesOutReferenceImagesOnlyAfterOlderLiveOnes) {
  Conversation c = sized_episode(2, 120);
  HistoryReport report;
  const auto out = apply_history(c, parse_history_policy("full"), &report);
  // Older live images first, then references; the current observation's image stays.
  EXPECT_EQ(images(out, false), 1);
  EXPECT_EQ(out.turns.back().blocks.back().kind, Block::Kind::image);
  EXPECT_EQ(images(out, true), 99);
  EXPECT_EQ(report.images_capped, 123 - 100);
}

TEST(History, ImageEstimatesAreTheLargerOfTheVendorsPublishedRules) {
  // 640 x 480: Anthropic 410, OpenAI 2 x 1 tiles = 425.
  EXPECT_EQ(estimate_image_tokens(640, 480), 425);
  // 1280 x 720: Anthropic 1229, OpenAI 3 x 2 tiles = 1105.
  EXPECT_EQ(estimate_image_tokens(1280, 720), 1229);
  EXPECT_EQ(estimate_image_tokens(0, 0), 1600);
  // At detail "low" OpenAI's part is 85: Anthropic's w h / 750 decides above that.
  EXPECT_EQ(estimate_image_tokens(640, 480, "low"), 410);
  EXPECT_EQ(estimate_image_tokens(200, 150, "low"), 85);
  EXPECT_EQ(estimate_image_tokens(400, 300, "low"), 160);
  EXPECT_EQ(estimate_image_tokens(400, 300), 255);
  Conversation c;
  c.system = std::string(400, 's');
  Turn t;
  t.blocks = {Block::make_text(std::string(100, 't')),
              Block::make_image({1}, "live_top", "live", "top", false, 640, 480)};
  c.turns.push_back(t);
  EXPECT_EQ(estimate_input_tokens(c), 125 + 425);
}

}  // namespace
}  // namespace gptpolicy::context
