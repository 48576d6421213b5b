#include "gptpolicy/context/reference_budget.hpp"

#include <algorithm>
#include <cmath>

#include "gptpolicy/context/history.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

int image_tokens(const std::vector<Block>& blocks) {
  int total = 0;
  for (const auto& b : blocks)
    if (b.kind == Block::Kind::image) total += estimate_image_tokens(b.width, b.height);
  return total;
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
  fit.tokens_before = fit.tokens_after = image_tokens(blocks);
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
  return fit_reference_images(
      blocks, static_cast<int>(kReferenceBudgetShare * policy.token_budget));
}

}  // namespace gptpolicy::context
