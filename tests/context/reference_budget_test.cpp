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
      total += estimate_image_tokens(size.width, size.height, b.detail);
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

TEST(ReferenceBudget, ImagesThatLowDetailShowsWholeAreMarkedLow) {
  auto blocks = three_view_demo(14);
  fit_reference_images(blocks, 11000);
  for (const auto& b : blocks) {
    if (b.kind != Block::Kind::image) continue;
    const auto size = perception::jpeg_size(b.jpeg);
    EXPECT_EQ(b.detail, std::max(size.width, size.height) <= 512 ? "low" : "") << size.width;
  }
  // Small already: marked without being re-encoded, and the estimate counts it.
  std::vector<Block> small = {Block::make_image(perception::encode_jpeg(gradient(320, 240)),
                                                "image_1", "goal", "top", true, 320, 240)};
  const auto before = small[0].jpeg;
  const auto fit = fit_reference_images(small, 22000);
  EXPECT_EQ(fit.resized, 0);
  EXPECT_EQ(fit.low_detail, 1);
  EXPECT_EQ(small[0].jpeg, before);
  EXPECT_EQ(small[0].detail, "low");
  EXPECT_EQ(fit.tokens_after, std::max(85, (320 * 240 + 749) / 750));
  // Larger than 512: left at the configured detail.
  std::vector<Block> large = {Block::make_image(perception::encode_jpeg(gradient(640, 480)),
                                                "image_1", "goal", "top", true, 640, 480)};
  EXPECT_EQ(fit_reference_images(large, 22000).low_detail, 0);
  EXPECT_EQ(large[0].detail, "");
}

TEST(ReferenceBudget, TheReferenceTextTakesItsPartOfTheShare) {
  auto policy = default_history_policy();
  const int share = static_cast<int>(kReferenceBudgetShare * policy.token_budget);
  auto plain = three_view_demo(14);
  auto wordy = plain;
  const std::string rows(4 * share / 2, 'x');  // text of half the share, in bytes / 4
  wordy.insert(wordy.begin(), Block::make_text(rows, true));
  const auto a = fit_references_for(policy, plain);
  const auto b = fit_references_for(policy, wordy);
  EXPECT_LE(decoded_tokens(plain), share - a.text_tokens);
  EXPECT_GE(b.text_tokens, share / 2);
  EXPECT_LE(decoded_tokens(wordy), share - b.text_tokens);
  EXPECT_LT(decoded_tokens(wordy), decoded_tokens(plain));
  // Other policies leave the references as they are.
  auto untouched = three_view_demo(14);
  const auto before = untouched;
  EXPECT_EQ(fit_references_for(parse_history_policy("full"), untouched).resized, 0);
  for (std::size_t i = 0; i < untouched.size(); ++i) {
    EXPECT_EQ(untouched[i].jpeg, before[i].jpeg);
    EXPECT_EQ(untouched[i].detail, "");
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
