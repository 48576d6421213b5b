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

TEST(Usage, CostFromTheEditablePriceTable) {
  const nlohmann::json prices = {{"models", {{"m", {{"input", 2.0}, {"cached_input", 0.5}, {"output", 8.0}}}}}};
  const nlohmann::json usage = {{"input_tokens", 1000000}, {"cached_tokens", 400000}, {"output_tokens", 100000}};
  EXPECT_NEAR(*estimate_cost(prices, "m", usage), 0.6 * 2.0 + 0.4 * 0.5 + 0.1 * 8.0, 1e-12);
  EXPECT_FALSE(estimate_cost(prices, "unknown", usage).has_value());
  EXPECT_TRUE(price_table().contains("models"));
}

TEST(Usage, JpegSizeFromTheFrameHeader) {
  // SOI, APP0 (length 4), SOF0 with height 480 and width 640.
  const std::vector<std::uint8_t> j = {0xFF, 0xD8, 0xFF, 0xE0, 0x00, 0x04, 0x00, 0x00,
                                       0xFF, 0xC0, 0x00, 0x11, 0x08, 0x01, 0xE0, 0x02, 0x80, 0x03};
  const auto s = jpeg_size(j);
  ASSERT_TRUE(s);
  EXPECT_EQ(s->first, 640);
  EXPECT_EQ(s->second, 480);
  EXPECT_FALSE(jpeg_size({0x00, 0x01}).has_value());
}

}  // namespace
}  // namespace gptpolicy::providers
