// The goal-image reference: a pinned caption and a pinned JPEG of the goal render.
#include "gptpolicy/context/goal_image.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::context {
namespace {

TEST(GoalImage, IsAPinnedCaptionAndAPinnedJpegOfTheGoal) {
  perception::Image goal;
  goal.width = 32;
  goal.height = 24;
  goal.rgb.assign(static_cast<size_t>(goal.width * goal.height * 3), 200);
  const auto blocks = goal_image_reference(goal, 80);
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0].kind, Block::Kind::text);
  EXPECT_NE(blocks[0].text.find("not the live scene"), std::string::npos);
  EXPECT_EQ(blocks[1].kind, Block::Kind::image);
  EXPECT_EQ(blocks[1].label, "goal_top");
  EXPECT_EQ(blocks[1].source, "goal");
  EXPECT_EQ(blocks[1].camera, "top");
  EXPECT_TRUE(blocks[0].pinned);
  EXPECT_TRUE(blocks[1].pinned);
  // A JPEG: SOI marker first, EOI last.
  ASSERT_GT(blocks[1].jpeg.size(), 4u);
  EXPECT_EQ(blocks[1].jpeg[0], 0xFF);
  EXPECT_EQ(blocks[1].jpeg[1], 0xD8);
  EXPECT_EQ(blocks[1].jpeg[blocks[1].jpeg.size() - 2], 0xFF);
  EXPECT_EQ(blocks[1].jpeg.back(), 0xD9);
}

TEST(GoalImage, ReferencesWithAGoalStartWithThePinnedInstruction) {
  perception::Image goal;
  goal.width = 8;
  goal.height = 6;
  goal.rgb.assign(static_cast<size_t>(goal.width * goal.height * 3), 90);
  const auto blocks = reference_blocks("arrange the blocks", goal_image_reference(goal));
  ASSERT_EQ(blocks.size(), 3u);
  EXPECT_EQ(blocks[0].kind, Block::Kind::text);
  EXPECT_EQ(blocks[0].text, "instruction:\narrange the blocks");
  EXPECT_TRUE(blocks[0].pinned);
  EXPECT_EQ(blocks[2].label, "goal_top");
  EXPECT_TRUE(has_goal_image(blocks));
}

TEST(GoalImage, OtherReferencesAreLeftAsTheyAre) {
  std::vector<Block> demo = {Block::make_text("HISTORICAL DEMONSTRATION.", true),
                             Block::make_image({1}, "image_1", "demonstration", "top", true)};
  EXPECT_FALSE(has_goal_image(demo));
  const auto blocks = reference_blocks("pick the towel", demo);
  ASSERT_EQ(blocks.size(), 2u);
  EXPECT_EQ(blocks[0].text, "HISTORICAL DEMONSTRATION.");
}

}  // namespace
}  // namespace gptpolicy::context
