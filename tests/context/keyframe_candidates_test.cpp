#include "gptpolicy/context/keyframe_candidates.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace gptpolicy::context {
namespace {

// An index of frames at the given times (as perception::index_video reports them).
CandidateVideo video(const std::string& camera, std::vector<double> times) {
  CandidateVideo v;
  v.camera = camera;
  v.index.file = camera + ".mp4";
  v.index.width = 320;
  v.index.height = 240;
  v.index.frame_times_s = std::move(times);
  v.index.duration_s = v.index.frame_times_s.back() - v.index.frame_times_s.front();
  return v;
}

CandidateVideo steady(const std::string& camera, double fps, double duration_s) {
  std::vector<double> t;
  for (int i = 0; i / fps <= duration_s + 1e-9; ++i) t.push_back(i / fps);
  return video(camera, t);
}

int count_in(const KeyframeCandidates& c, double from, double to) {
  return static_cast<int>(
      std::count_if(c.candidates.begin(), c.candidates.end(),
                    [&](const auto& x) { return x.t_s >= from - 1e-9 && x.t_s <= to + 1e-9; }));
}

TEST(KeyframeCandidates, ShortVideoIsSampledAtAboutTwoFramesPerSecondWithBothEnds) {
  const auto c = make_keyframe_candidates({steady("top", 30.0, 10.0)}, {});
  ASSERT_EQ(c.windows.size(), 1u);
  ASSERT_EQ(c.candidates.size(), 21u);  // 0, 0.5, ..., 10 s
  EXPECT_DOUBLE_EQ(c.candidates.front().t_s, 0.0);
  EXPECT_NEAR(c.candidates.back().t_s, 10.0, 1e-9);
  for (std::size_t i = 1; i < c.candidates.size(); ++i) {
    const double gap = c.candidates[i].t_s - c.candidates[i - 1].t_s;
    EXPECT_NEAR(gap, 0.5, 1.0 / 30 + 1e-9) << i;
  }
  EXPECT_EQ(c.windows[0].first, 0);
  EXPECT_EQ(c.windows[0].last, 20);
}

TEST(KeyframeCandidates, EachThirtySecondWindowHoldsAtMostTwentyFourAndSharesItsBoundary) {
  const auto c = make_keyframe_candidates({steady("top", 30.0, 100.0)}, {});
  ASSERT_EQ(c.windows.size(), 4u);  // 25 s each: none longer than 30 s
  for (std::size_t w = 0; w < c.windows.size(); ++w) {
    const auto& win = c.windows[w];
    EXPECT_LE(win.end_s - win.start_s, 30.0 + 1e-9);
    EXPECT_EQ(count_in(c, win.start_s, win.end_s), win.last - win.first + 1);
    EXPECT_LE(win.last - win.first + 1, 24) << w;
    EXPECT_GE(win.last - win.first + 1, 20) << w;  // still close to the cap
    if (w > 0) {
      EXPECT_EQ(c.windows[w - 1].last, win.first) << "windows share a boundary frame";
    }
  }
  EXPECT_EQ(c.windows.front().first, 0);
  EXPECT_EQ(c.windows.back().last, static_cast<int>(c.candidates.size()) - 1);
  EXPECT_NEAR(c.candidates.back().t_s, 100.0, 1e-9);
  for (std::size_t i = 1; i < c.candidates.size(); ++i)
    EXPECT_GT(c.candidates[i].t_s, c.candidates[i - 1].t_s);
}

TEST(KeyframeCandidates, ActionEventsAddFramesThreeTenthsOfASecondEitherSide) {
  const auto plain = make_keyframe_candidates({steady("top", 30.0, 10.0)}, {});
  const auto c = make_keyframe_candidates({steady("top", 30.0, 10.0)}, {5.1});
  EXPECT_EQ(c.candidates.size(), plain.candidates.size() + 2);
  std::vector<double> flagged;
  for (const auto& x : c.candidates)
    if (x.near_event) flagged.push_back(x.t_s);
  ASSERT_EQ(flagged.size(), 2u);
  EXPECT_NEAR(flagged[0], 4.8, 1.0 / 60 + 1e-9);
  EXPECT_NEAR(flagged[1], 5.4, 1.0 / 60 + 1e-9);
  EXPECT_EQ(c.event_times_s, std::vector<double>{5.1});
}

TEST(KeyframeCandidates, EventsOutsideTheVideoAreReportedNotAdded) {
  const auto c = make_keyframe_candidates({steady("top", 30.0, 10.0)}, {42.0});
  EXPECT_EQ(c.candidates.size(), 21u);
  ASSERT_FALSE(c.warnings.empty());
  EXPECT_NE(c.warnings[0].find("outside"), std::string::npos);
}

TEST(KeyframeCandidates, WristFrameFiveHundredthsAwayPairsFifteenHundredthsDoesNot) {
  // Top at 30 fps; two wrist cameras with a frame every second, 0.05 s and 0.15 s late.
  std::vector<double> near{0.0}, far{0.0};
  for (int s = 1; s <= 10; ++s) {
    near.push_back(s + 0.05);
    far.push_back(s + 0.15);
  }
  const auto c = make_keyframe_candidates(
      {steady("top", 30.0, 10.0), video("left_wrist", near), video("right_wrist", far)}, {});
  int checked = 0;
  for (const auto& x : c.candidates) {
    const double whole = std::round(x.t_s);
    if (std::abs(x.t_s - whole) > 1e-9 || whole < 1.0 || whole > 9.0) continue;
    ++checked;
    ASSERT_TRUE(x.views.count("left_wrist")) << x.t_s;
    EXPECT_NEAR(x.views.at("left_wrist").t_s, whole + 0.05, 1e-9);
    EXPECT_FALSE(x.views.count("right_wrist")) << x.t_s;
    EXPECT_NE(std::find(x.absent.begin(), x.absent.end(), "right_wrist"), x.absent.end());
  }
  EXPECT_GE(checked, 9);
  // Halfway between wrist frames neither pairs, and the absence is recorded.
  const auto half = std::find_if(c.candidates.begin(), c.candidates.end(),
                                 [](const auto& x) { return std::abs(x.t_s - 2.5) < 1e-9; });
  ASSERT_NE(half, c.candidates.end());
  EXPECT_EQ(half->absent.size(), 2u);
  EXPECT_FALSE(c.warnings.empty());
}

TEST(KeyframeCandidates, SingleFrameVideoGivesOneCandidate) {
  const auto c = make_keyframe_candidates({video("top", {0.0})}, {});
  ASSERT_EQ(c.candidates.size(), 1u);
  ASSERT_EQ(c.windows.size(), 1u);
  EXPECT_EQ(c.windows[0].first, 0);
  EXPECT_EQ(c.windows[0].last, 0);
}

TEST(KeyframeCandidates, RefusesNoViewsAndRepeatedCameras) {
  EXPECT_THROW(make_keyframe_candidates({}, {}), std::invalid_argument);
  EXPECT_THROW(make_keyframe_candidates({steady("top", 10, 2), steady("top", 10, 2)}, {}),
               std::invalid_argument);
}

}  // namespace
}  // namespace gptpolicy::context
