// Blocks, turns and the system prompt of the provider-neutral conversation.
#include "gptpolicy/context/conversation.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::context {
namespace {

TEST(Conversation, TextBlocksCarryTheirTextAndPin) {
  const Block b = Block::make_text("goal:", true);
  EXPECT_EQ(b.kind, Block::Kind::text);
  EXPECT_EQ(b.text, "goal:");
  EXPECT_TRUE(b.pinned);
  EXPECT_TRUE(b.jpeg.empty());
  EXPECT_FALSE(Block::make_text("x").pinned);
}

TEST(Conversation, ImageBlocksCarryTheEncodersSizeAndTheirLabels) {
  const Block b = Block::make_image({0xff, 0xd8, 0xff}, "live_top", "live", "top", false, 640, 480);
  EXPECT_EQ(b.kind, Block::Kind::image);
  EXPECT_EQ(b.jpeg, (std::vector<std::uint8_t>{0xff, 0xd8, 0xff}));
  EXPECT_EQ(b.label, "live_top");
  EXPECT_EQ(b.source, "live");
  EXPECT_EQ(b.camera, "top");
  EXPECT_EQ(b.width, 640);
  EXPECT_EQ(b.height, 480);
  EXPECT_FALSE(b.pinned);
  const Block unknown = Block::make_image({1}, "goal_top", "goal", "top", true);
  EXPECT_EQ(unknown.width, 0);
  EXPECT_TRUE(unknown.pinned);
}

TEST(Conversation, TurnsStartAsUserTurnsWithNoApiItems) {
  const Turn t;
  EXPECT_EQ(t.role, Turn::Role::user);
  EXPECT_TRUE(t.api_items.is_array());
  EXPECT_TRUE(t.api_items.empty());
  EXPECT_FALSE(t.is_error);
  const Conversation c;
  EXPECT_EQ(c.step, 0);
  EXPECT_TRUE(c.turns.empty());
}

TEST(Conversation, TheSystemPromptLoadsAndAMissingOneIsNamed) {
  const std::string system = load_system_prompt();
  EXPECT_GT(system.size(), 100u);
  EXPECT_FALSE(
      load_system_prompt(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/prompts/review.md").empty());
  try {
    load_system_prompt("/nonexistent/prompt.md");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/prompt.md"), std::string::npos);
  }
}

}  // namespace
}  // namespace gptpolicy::context
