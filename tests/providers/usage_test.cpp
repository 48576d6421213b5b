#include "gptpolicy/providers/usage.hpp"

#include <gtest/gtest.h>

namespace gptpolicy::providers {
namespace {

TEST(Usage, ImageTokenEstimatesPerProvider) {
  EXPECT_EQ(estimate_image_tokens("anthropic", 640, 480), 410);  // 307200 / 750 = 409.6
  // OpenAI high detail: 640x480 stays, short side 480 < 768: 2 x 1 tiles.
  EXPECT_EQ(estimate_image_tokens("openai-chat", 640, 480), 85 + 170 * 2);
  // 2048x4096 fits to 1024x2048, then short side to 768: 768x1536, 2 x 3 tiles.
  EXPECT_EQ(estimate_image_tokens("openai-responses", 2048, 4096), 85 + 170 * 6);
  EXPECT_EQ(estimate_image_tokens("openai-chat", 640, 480, "low"), 85);
}

TEST(Usage, ABlockDetailHintAppliesWhereTheConfiguredDetailIsAuto) {
  auto b = context::Block::make_image({}, "image_1", "demonstration", "top", true, 400, 300);
  EXPECT_EQ(image_detail_for("auto", b), "auto");
  b.detail = "low";
  EXPECT_EQ(image_detail_for("auto", b), "low");
  EXPECT_EQ(image_detail_for("high", b), "high");  // the user's explicit choice wins
  context::Conversation c;
  c.turns.push_back({});
  c.turns[0].blocks = {b, context::Block::make_image({}, "live_top", "live", "top", false, 400, 300)};
  EXPECT_EQ(estimate_conversation_image_tokens("openai-responses", c), 85 + 255);
  EXPECT_EQ(estimate_conversation_image_tokens("openai-responses", c, "high"), 255 + 255);
  EXPECT_EQ(estimate_conversation_image_tokens("anthropic", c), 160 + 160);
}

TEST(Usage, CostFromTheEditablePriceTable) {
  const nlohmann::json prices = {
      {"models", {{"m", {{"input", 2.0}, {"cached_input", 0.5}, {"output", 8.0}}}}}};
  const nlohmann::json usage = {
      {"input_tokens", 1000000}, {"cached_tokens", 400000}, {"output_tokens", 100000}};
  EXPECT_NEAR(*estimate_cost(prices, "m", usage), 0.6 * 2.0 + 0.4 * 0.5 + 0.1 * 8.0, 1e-12);
  EXPECT_FALSE(estimate_cost(prices, "unknown", usage).has_value());
  EXPECT_TRUE(price_table().contains("models"));
}

TEST(Usage, AnthropicCacheReadsAndWritesAreEachPricedAtTheirRate) {
  // Published claude-3-5-sonnet rates per million: input 3, cache write 3.75 (1.25x), cache read
  // 0.30 (0.1x), output 15. Usage as the parser records it: input_tokens is the whole input.
  const nlohmann::json usage = {{"input_tokens", 12 + 4800},
                                {"cached_tokens", 4800},
                                {"cache_creation_tokens", 0},
                                {"output_tokens", 415}};
  const double expected = (12 * 3.0 + 4800 * 0.30 + 415 * 15.0) / 1e6;
  EXPECT_NEAR(expected, 0.0077, 5e-5);
  EXPECT_NEAR(*estimate_cost(price_table(), "claude-3-5-sonnet-latest", usage), expected, 1e-12);
  const nlohmann::json writes = {{"input_tokens", 100 + 2000},
                                 {"cached_tokens", 0},
                                 {"cache_creation_tokens", 2000},
                                 {"output_tokens", 0}};
  EXPECT_NEAR(*estimate_cost(price_table(), "claude-3-5-sonnet-latest", writes),
              (100 * 3.0 + 2000 * 3.75) / 1e6, 1e-12);
  const auto& haiku = price_table()["models"]["claude-3-5-haiku-latest"];
  EXPECT_DOUBLE_EQ(haiku["cache_write"].get<double>(), 1.25 * haiku["input"].get<double>());
  EXPECT_NEAR(haiku["cached_input"].get<double>(), 0.1 * haiku["input"].get<double>(), 1e-12);
}

TEST(Usage, ABrokenPriceEntryGivesNoEstimateRatherThanAnException) {
  EXPECT_FALSE(estimate_cost(nlohmann::json::array(), "m", {}).has_value());
  EXPECT_FALSE(estimate_cost({{"models", "x"}}, "m", {}).has_value());
  EXPECT_FALSE(estimate_cost({{"models", {{"m", 5}}}}, "m", {}).has_value());
  EXPECT_NEAR(*estimate_cost({{"models", {{"m", {{"input", "x"}, {"output", 1.0}}}}}}, "m",
                             {{"output_tokens", 1000000}}),
              1.0, 1e-12);
}

TEST(Usage, ImageTokensComeFromTheSizesTheEncoderGave) {
  context::Conversation c;
  context::Turn t;
  t.blocks.push_back(
      context::Block::make_image({0xff, 0xd8}, "live_top", "live", "top", false, 640, 480));
  t.blocks.push_back(context::Block::make_text("x"));
  c.turns.push_back(t);
  EXPECT_EQ(estimate_conversation_image_tokens("anthropic", c), 410);
  EXPECT_EQ(estimate_conversation_image_tokens("openai-chat", c), 85 + 170 * 2);
}

}  // namespace
}  // namespace gptpolicy::providers
