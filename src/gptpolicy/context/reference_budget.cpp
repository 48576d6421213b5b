#include "gptpolicy/context/reference_budget.hpp"

#include <algorithm>
#include <cmath>

#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/context/history.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

int image_tokens(const std::vector<Block>& blocks) {
  int total = 0;
  for (const auto& b : blocks)
    if (b.kind == Block::Kind::image) total += estimate_image_tokens(b.width, b.height, b.detail);
  return total;
}

// Marks an image of known size that "low" shows whole; returns whether it did.
bool mark_low_detail(Block& b) {
  if (b.width <= 0 || b.height <= 0 || std::max(b.width, b.height) > kLowDetailSide ||
      b.detail == "low")
    return false;
  b.detail = "low";
  return true;
}

}  // namespace

ReferenceFit fit_reference_images(std::vector<Block>& blocks, int token_budget, int min_side,
                                  int jpeg_quality) {
  ReferenceFit fit;
  for (auto& b : blocks) {
    if (b.kind != Block::Kind::image) continue;
    ++fit.images;
    if (b.width <= 0 || b.height <= 0) {  // the estimate needs the real size
      try {
        const auto size = perception::jpeg_size(b.jpeg);
        b.width = size.width, b.height = size.height;
      } catch (const std::exception&) {
      }
    }
  }
  fit.tokens_before = image_tokens(blocks);
  for (auto& b : blocks)
    if (b.kind == Block::Kind::image) fit.low_detail += mark_low_detail(b);
  fit.tokens_after = image_tokens(blocks);
  std::vector<bool> resized(blocks.size(), false), undecodable(blocks.size(), false);
  // Tokens grow with area: each round scales sides by the square root of what is still in
  // excess (tile-based estimates fall in steps, hence the rounds).
  for (int round = 0; round < 8 && fit.tokens_after > token_budget; ++round) {
    const double scale = std::min(
        0.95, std::sqrt(static_cast<double>(std::max(1, token_budget)) / fit.tokens_after));
    bool changed = false;
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      auto& b = blocks[i];
      if (b.kind != Block::Kind::image || b.width <= 0 || b.height <= 0 || undecodable[i])
        continue;
      const int side = std::max(b.width, b.height);
      const int want = std::max(min_side, static_cast<int>(std::floor(side * scale)));
      if (want >= side) continue;
      try {
        const auto small = perception::resize_to_fit(perception::decode_jpeg(b.jpeg), want);
        b.jpeg = perception::encode_jpeg(small, jpeg_quality);
        b.width = small.width, b.height = small.height;
        fit.low_detail += mark_low_detail(b);
        resized[i] = changed = true;
      } catch (const std::exception&) {
        undecodable[i] = true;  // left as it is
      }
    }
    fit.tokens_after = image_tokens(blocks);
    if (!changed) break;
  }
  fit.resized = static_cast<int>(std::count(resized.begin(), resized.end(), true));
  return fit;
}

ReferenceFit fit_references_for(const HistoryPolicy& policy, std::vector<Block>& blocks) {
  if (policy.kind != HistoryPolicy::Kind::bounded || policy.token_budget <= 0) return {};
  std::size_t text_bytes = 0;
  for (const auto& b : blocks)
    if (b.kind == Block::Kind::text) text_bytes += b.text.size();
  const int text_tokens = static_cast<int>((text_bytes + 3) / 4);  // as estimate_input_tokens
  const int share = static_cast<int>(kReferenceBudgetShare * policy.token_budget);
  auto fit = fit_reference_images(blocks, std::max(share / 10, share - text_tokens));
  fit.text_tokens = text_tokens;
  return fit;
}

double fit_action_samples_for(const HistoryPolicy& policy, Demonstration& demo) {
  if (policy.kind != HistoryPolicy::Kind::bounded || policy.token_budget <= 0) return 0;
  const int budget = static_cast<int>(kActionRowsBudgetShare * policy.token_budget);
  if (estimate_action_row_tokens(demo) <= budget) return 0;
  return fit_action_samples(demo, budget);
}

}  // namespace gptpolicy::context
