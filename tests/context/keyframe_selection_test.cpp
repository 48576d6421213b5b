#include "gptpolicy/context/keyframe_selection.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

namespace gptpolicy::context {
namespace {

using nlohmann::json;

// Candidates at 0.5 s steps with the given views, each paired.
KeyframeCandidates candidates(int n, std::vector<std::string> cameras = {"top"},
                              double window_s = 0.0) {
  KeyframeCandidates c;
  c.cameras = cameras;
  for (int i = 0; i < n; ++i) {
    Candidate x;
    x.t_s = 0.5 * i;
    for (const auto& cam : cameras) x.views[cam] = {i, x.t_s};
    c.candidates.push_back(x);
  }
  c.duration_s = 0.5 * (n - 1);
  if (window_s <= 0.0) {
    c.windows.push_back({0, n - 1, 0.0, c.duration_s});
  } else {
    const int per = static_cast<int>(window_s / 0.5);
    for (int first = 0; first < n - 1; first += per) {
      const int last = std::min(n - 1, first + per);
      c.windows.push_back({first, last, 0.5 * first, 0.5 * last});
    }
  }
  return c;
}

perception::Image flat(int value) {
  perception::Image img;
  img.width = 32;
  img.height = 24;
  img.rgb.assign(32 * 24 * 3, static_cast<std::uint8_t>(value));
  return img;
}

// Every candidate's images from a brightness per candidate.
CandidateDecoder decoder(const KeyframeCandidates& c, std::vector<int> brightness,
                         int* calls = nullptr) {
  return [&c, brightness, calls](const std::vector<int>& ids, int) {
    if (calls) ++*calls;
    std::vector<CandidateImages> out;
    for (int id : ids) {
      CandidateImages images;
      for (const auto& cam : c.cameras) images[cam] = flat(brightness.at(id));
      out.push_back(images);
    }
    return out;
  };
}

std::vector<int> indices(const KeyframeSelection& s) {
  std::vector<int> out;
  for (const auto& k : s.keyframes) out.push_back(k.candidate);
  return out;
}

ReplyRules rules(std::vector<int> allowed, int max = 24, std::vector<int> required = {}) {
  return {std::move(allowed), max, std::move(required)};
}

std::string reply(std::vector<int> idx) {
  json kfs = json::array();
  for (int i : idx)
    kfs.push_back({{"index", i},
                   {"stage", "s" + std::to_string(i)},
                   {"subtask", "t"},
                   {"observation", "o"},
                   {"roles", {{"left", "holds"}, {"right", nullptr}}},
                   {"result", "r"},
                   {"reason", "why"}});
  return json{{"summary", "all"}, {"keyframes", kfs}}.dump();
}

TEST(KeyframeLimit, IsTwentyFourOrFortyEightImagesAcrossTheViews) {
  EXPECT_EQ(keyframe_limit(1), 24);
  EXPECT_EQ(keyframe_limit(2), 24);
  EXPECT_EQ(keyframe_limit(3), 16);
  EXPECT_EQ(keyframe_limit(5), 9);
}

TEST(SelectionReply, ReadsAValidReplyBareOrFenced) {
  for (const std::string& text : {reply({0, 3, 5}), "```json\n" + reply({0, 3, 5}) + "\n```"}) {
    const auto r = parse_selection_reply(text, rules({0, 1, 2, 3, 4, 5}));
    ASSERT_TRUE(r) << r.error().message;
    EXPECT_EQ(indices(*r), (std::vector<int>{0, 3, 5}));
    EXPECT_EQ(r->summary, "all");
    EXPECT_EQ(r->keyframes[1].stage, "s3");
    EXPECT_EQ(r->keyframes[1].roles.at("left"), "holds");
    EXPECT_FALSE(r->keyframes[1].roles.count("right")) << "a null role is no role";
  }
}

TEST(SelectionReply, NullAnnotationsReadAsEmpty) {
  const auto r = parse_selection_reply(
      R"({"summary": null, "keyframes": [{"index": 2, "stage": null, "roles": null}]})",
      rules({1, 2}));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->keyframes[0].stage, "");
  EXPECT_TRUE(r->keyframes[0].roles.empty());
}

TEST(SelectionReply, RefusesEachKindOfBadReplyWithItsReason) {
  using R = SelectionRejectionReason;
  const std::vector<std::pair<std::string, R>> cases = {
      {"not json", R::malformed_json},
      {"[1, 2]", R::malformed_json},
      {R"({"summary": "x"})", R::missing_field},
      {R"({"keyframes": {}})", R::wrong_type},
      {R"({"keyframes": []})", R::empty},
      {R"({"keyframes": [3]})", R::wrong_type},
      {R"({"keyframes": [{"stage": "x"}]})", R::missing_field},
      {R"({"keyframes": [{"index": "1"}]})", R::wrong_type},
      {R"({"keyframes": [{"index": 1.5}]})", R::wrong_type},
      {R"({"keyframes": [{"index": 9}]})", R::unknown_index},
      {R"({"keyframes": [{"index": -1}]})", R::unknown_index},
      {R"({"keyframes": [{"index": 18446744073709551615}]})", R::unknown_index},
      {R"({"keyframes": [{"index": 2}, {"index": 1}]})", R::not_chronological},
      {R"({"keyframes": [{"index": 1}, {"index": 1}]})", R::not_chronological},
      {R"({"keyframes": [{"index": 1, "stage": 5}]})", R::wrong_type},
      {R"({"keyframes": [{"index": 1, "roles": ["a"]}]})", R::wrong_type},
      {R"({"keyframes": [{"index": 1, "roles": {"left": 1}}]})", R::wrong_type},
      {R"({"summary": 3, "keyframes": [{"index": 1}]})", R::wrong_type},
      {R"({"keyframes": [{"index": 0}, {"index": 1}, {"index": 2}]})", R::too_many},
      {R"({"keyframes": [{"index": 1}, {"index": 2}]})", R::missing_required},
  };
  for (const auto& [text, reason] : cases) {
    const auto r = parse_selection_reply(text, rules({0, 1, 2}, 2, {0}));
    ASSERT_FALSE(r) << text;
    EXPECT_EQ(r.error().reason, reason) << text << ": " << r.error().message;
    EXPECT_FALSE(r.error().message.empty());
  }
}

TEST(SelectionReply, AcceptsAnIntegralFloatIndex) {
  const auto r = parse_selection_reply(R"({"keyframes": [{"index": 2.0}]})", rules({2}));
  ASSERT_TRUE(r);
  EXPECT_EQ(r->keyframes[0].candidate, 2);
}

TEST(SelectionSchema, ListsTheSuppliedIndicesAndTheLimit) {
  const auto s = selection_output_schema(rules({3, 4, 7}, 2));
  EXPECT_EQ(s["properties"]["keyframes"]["maxItems"], 2);
  EXPECT_EQ(s["properties"]["keyframes"]["items"]["properties"]["index"]["enum"], json({3, 4, 7}));
}

TEST(HeuristicSelector, StaticVideoGivesFirstAndLastOnly) {
  const auto c = candidates(21);
  const auto s = select_keyframes_heuristic(c, decoder(c, std::vector<int>(21, 80)), {});
  EXPECT_EQ(indices(s), (std::vector<int>{0, 20}));
  EXPECT_EQ(s.selector, "heuristic");
}

TEST(HeuristicSelector, KeepsBothSidesOfASceneChange) {
  const auto c = candidates(21);
  std::vector<int> b(21, 20);
  for (int i = 12; i < 21; ++i) b[i] = 220;  // a cut between candidates 11 and 12
  const auto s = select_keyframes_heuristic(c, decoder(c, b), {});
  const auto idx = indices(s);
  for (int want : {0, 11, 12, 20})
    EXPECT_NE(std::find(idx.begin(), idx.end(), want), idx.end()) << want;
  EXPECT_TRUE(std::is_sorted(idx.begin(), idx.end()));
}

TEST(HeuristicSelector, SpreadsFramesOverSteadyMotionWithinTheLimitForThreeViews) {
  const auto c = candidates(40, {"top", "left_wrist", "right_wrist"});
  std::vector<int> b;
  for (int i = 0; i < 40; ++i) b.push_back(i * 6);  // steady change: motion energy everywhere
  SelectionSettings settings;
  settings.heuristic_target = 30;  // above the limit: min(24, 48 / 3) = 16 wins
  const auto s = select_keyframes_heuristic(c, decoder(c, b), {}, settings);
  const auto idx = indices(s);
  EXPECT_LE(idx.size(), 16u);
  EXPECT_GE(idx.size(), 12u);
  EXPECT_EQ(idx.front(), 0);
  EXPECT_EQ(idx.back(), 39);
  EXPECT_TRUE(std::adjacent_find(idx.begin(), idx.end(), std::greater_equal<int>()) == idx.end());
}

TEST(HeuristicSelector, KeepsEventFramesAndTakesStagesFromTheNoteBefore) {
  auto c = candidates(21);
  c.candidates[7].near_event = true;  // t = 3.5
  c.candidates[9].near_event = true;  // t = 4.5
  c.event_times_s = {4.0};
  const std::vector<StageNote> notes = {{1.0, "move_to", "approach"}, {4.2, "grip", "grasp"}};
  const auto s = select_keyframes_heuristic(c, decoder(c, std::vector<int>(21, 80)), notes);
  EXPECT_EQ(indices(s), (std::vector<int>{0, 7, 9, 20}));
  EXPECT_EQ(s.keyframes[0].stage, "");  // t = 0: no note yet
  EXPECT_EQ(s.keyframes[1].stage, "approach");
  EXPECT_EQ(s.keyframes[1].subtask, "move_to");
  EXPECT_EQ(s.keyframes[2].stage, "grasp");
  EXPECT_NE(s.keyframes[1].reason.find("before"), std::string::npos);
  EXPECT_NE(s.keyframes[2].reason.find("after"), std::string::npos);
}

// Events all through a long demonstration (a recording has dozens): the kept ones cover its
// whole length, not only the first events up to the limit.
TEST(HeuristicSelector, EventsBeyondTheBudgetAreKeptSpreadOverTheWholeDemonstration) {
  auto c = candidates(201, {"top", "left_wrist", "right_wrist"});  // 100 s
  for (int e = 1; e <= 20; ++e) {
    const double t = 5.0 * e - 2.5;  // 2.5, 7.5, ... 97.5 s; frames 0.5 s either side
    c.event_times_s.push_back(t);
    c.candidates[static_cast<std::size_t>(2 * t - 1)].near_event = true;
    c.candidates[static_cast<std::size_t>(2 * t + 1)].near_event = true;
  }
  const auto s = select_keyframes_heuristic(c, decoder(c, std::vector<int>(201, 80)), {});
  const auto idx = indices(s);
  ASSERT_LE(idx.size(), 16u);
  std::vector<double> times;
  for (int i : idx) times.push_back(0.5 * i);
  double widest = 0.0;
  for (std::size_t k = 1; k < times.size(); ++k) widest = std::max(widest, times[k] - times[k - 1]);
  EXPECT_LT(widest, 30.0) << "keyframes leave a long stretch of the demonstration out";
  int events_late = 0;
  for (const auto& k : s.keyframes)
    if (k.reason.find("event") != std::string::npos && 0.5 * k.candidate > 50.0) ++events_late;
  EXPECT_GE(events_late, 2);
}

// A model that answers from a script and keeps every conversation it was sent.
struct ScriptedModel {
  std::vector<std::string> replies;
  std::vector<Conversation> seen;
  ModelCall call() {
    return [this](const Conversation& c) -> Expected<std::string, std::string> {
      seen.push_back(c);
      if (seen.size() > replies.size()) return unexpected(std::string("script exhausted"));
      return replies[seen.size() - 1];
    };
  }
};

TEST(ModelSelector, AsksEachWindowThenReviewsKeepingFirstAndLast) {
  const auto c = candidates(21, {"top"}, 5.0);  // windows 0-10 and 10-20
  ASSERT_EQ(c.windows.size(), 2u);
  ScriptedModel m{{reply({0, 4, 10}), reply({10, 15}), reply({0, 4, 15, 20})}, {}};
  std::ostringstream progress;
  ModelSelectionStats stats;
  const auto s = select_keyframes_by_model(c, decoder(c, std::vector<int>(21, 50)), m.call(),
                                           "open the box", {}, {}, &progress, &stats);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(indices(*s), (std::vector<int>{0, 4, 15, 20}));
  EXPECT_EQ(stats.calls, 3);
  ASSERT_EQ(m.seen.size(), 3u);
  // Window 1 shows candidates 0..10 only, each with its image, and the P0a schema.
  int images = 0;
  for (const auto& b : m.seen[0].turns[0].blocks)
    if (b.kind == Block::Kind::image) {
      ++images;
      EXPECT_EQ(b.source, "demonstration");
    }
  EXPECT_EQ(images, 11);
  EXPECT_NE(m.seen[0].system.find("\"maxItems\""), std::string::npos);
  EXPECT_NE(m.seen[0].turns[0].blocks[0].text.find("open the box"), std::string::npos);
  // The review sees the union 0, 4, 10, 15 plus the added last frame 20.
  images = 0;
  for (const auto& b : m.seen[2].turns[0].blocks) images += b.kind == Block::Kind::image;
  EXPECT_EQ(images, 5);
  EXPECT_NE(progress.str().find("window 2/2"), std::string::npos);
}

TEST(ModelSelector, RetriesABadReplyWithTheReason) {
  const auto c = candidates(5);
  ScriptedModel m{{reply({0, 9}), reply({0, 4}), reply({4}), reply({0, 4})}, {}};
  ModelSelectionStats stats;
  const auto s = select_keyframes_by_model(c, decoder(c, std::vector<int>(5, 50)), m.call(), "", {},
                                           {}, nullptr, &stats);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(indices(*s), (std::vector<int>{0, 4}));
  EXPECT_EQ(stats.calls, 4);
  EXPECT_EQ(stats.refused, 2);  // the unknown index 9, then the review without frame 0
  // The retry carries the refused reply and why it was refused.
  ASSERT_EQ(m.seen[1].turns.size(), 3u);
  EXPECT_EQ(m.seen[1].turns[1].role, Turn::Role::assistant);
  EXPECT_NE(m.seen[1].turns[2].blocks[0].text.find("unknown_index"), std::string::npos);
  EXPECT_NE(m.seen[3].turns[2].blocks[0].text.find("missing_required"), std::string::npos);
}

TEST(ModelSelector, GivesUpWithAClearErrorWhenRepliesStayInvalid) {
  const auto c = candidates(5);
  ScriptedModel m{{"nonsense", "{\"keyframes\": 3}", "[]"}, {}};
  SelectionSettings settings;
  settings.retries = 2;
  const auto s =
      select_keyframes_by_model(c, decoder(c, std::vector<int>(5, 50)), m.call(), "", {}, settings);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().stage, "window 1/1");
  EXPECT_NE(s.error().message.find("3 attempts"), std::string::npos) << s.error().message;
  EXPECT_EQ(m.seen.size(), 3u);
}

TEST(ModelSelector, AProviderFailureEndsTheSelection) {
  const auto c = candidates(5);
  ScriptedModel m{{}, {}};
  const auto s =
      select_keyframes_by_model(c, decoder(c, std::vector<int>(5, 50)), m.call(), "", {}, {});
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("script exhausted"), std::string::npos);
  EXPECT_EQ(m.seen.size(), 1u) << "a failed call is not retried here (the provider retries)";
}

}  // namespace
}  // namespace gptpolicy::context
