#include "gptpolicy/context/reference_budget.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/context/history.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

perception::Image gradient(int w, int h) {
  perception::Image im;
  im.width = w, im.height = h;
  im.rgb.resize(static_cast<std::size_t>(w) * h * 3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)
        im.rgb[(static_cast<std::size_t>(y) * w + x) * 3 + c] =
            static_cast<std::uint8_t>((x * (c + 1) + y * 3) % 256);
  return im;
}

// A three-view demonstration as demo_blocks makes it: a record text, then its images.
std::vector<Block> three_view_demo(int keyframes) {
  std::vector<Block> blocks;
  const auto jpeg = perception::encode_jpeg(gradient(640, 480));
  int n = 0;
  for (int k = 0; k < keyframes; ++k) {
    blocks.push_back(Block::make_text("{\"t_s\": " + std::to_string(k) + "}", true));
    for (const char* cam : {"top", "left_wrist", "right_wrist"})
      blocks.push_back(Block::make_image(jpeg, "image_" + std::to_string(++n), "demonstration",
                                         cam, true, 640, 480));
  }
  return blocks;
}

// Tokens recomputed from the bytes: the size each JPEG really has.
int decoded_tokens(const std::vector<Block>& blocks) {
  int total = 0;
  for (const auto& b : blocks)
    if (b.kind == Block::Kind::image) {
      const auto size = perception::jpeg_size(b.jpeg);
      total += estimate_image_tokens(size.width, size.height);
    }
  return total;
}

TEST(ReferenceBudget, AThreeViewDemonstrationIsShownSmallerWithinTheBudget) {
  auto blocks = three_view_demo(14);  // 42 images
  const auto before = blocks;
  const int budget = 11000;
  ASSERT_GT(decoded_tokens(blocks), budget);
  const auto fit = fit_reference_images(blocks, budget);
  EXPECT_EQ(fit.images, 42);
  EXPECT_EQ(fit.resized, 42);
  EXPECT_LE(decoded_tokens(blocks), budget);
  EXPECT_EQ(fit.tokens_after, decoded_tokens(blocks));
  ASSERT_EQ(blocks.size(), before.size());
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    EXPECT_EQ(blocks[i].kind, before[i].kind);
    EXPECT_EQ(blocks[i].label, before[i].label);
    EXPECT_EQ(blocks[i].text, before[i].text);
    EXPECT_TRUE(blocks[i].pinned);
    if (blocks[i].kind != Block::Kind::image) continue;
    const auto size = perception::jpeg_size(blocks[i].jpeg);
    EXPECT_LT(size.width, 640);
    EXPECT_EQ(size.width, blocks[i].width);
    EXPECT_NEAR(static_cast<double>(size.width) / size.height, 640.0 / 480.0, 0.02);
    EXPECT_GE(std::max(size.width, size.height), 256);  // still legible, never below min_side
  }
}

TEST(ReferenceBudget, ReferencesWithinTheBudgetAreLeftByteForByte) {
  auto blocks = three_view_demo(2);
  const auto before = blocks;
  const auto fit = fit_reference_images(blocks, 22000);
  EXPECT_EQ(fit.resized, 0);
  for (std::size_t i = 0; i < blocks.size(); ++i) EXPECT_EQ(blocks[i].jpeg, before[i].jpeg);
}

TEST(ReferenceBudget, AnUndecodableImageIsLeftAsItIs) {
  auto blocks = three_view_demo(14);
  blocks[1].jpeg = {0xFF, 0xD8, 0x00, 0x01};  // not a JPEG, size claimed 640 x 480
  const auto bad = blocks[1].jpeg;
  const auto fit = fit_reference_images(blocks, 11000);
  EXPECT_EQ(blocks[1].jpeg, bad);
  EXPECT_EQ(fit.resized, 41);
}

}  // namespace
}  // namespace gptpolicy::context
