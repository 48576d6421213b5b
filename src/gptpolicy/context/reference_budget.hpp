// Reference images within a token budget: a three-view demonstration (42-48 images) costs about
// 18,000-20,000 input tokens at 640 x 480 alone, more than a bounded request can carry beside
// the live scene, so its pinned images are shown smaller (never dropped, never upscaled).
#pragma once

#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/history.hpp"

namespace gptpolicy::context {

//! Share of the bounded policy's token budget the references may take.
inline constexpr double kReferenceBudgetShare = 0.5;

struct ReferenceFit {
  int images = 0;         //!< image blocks among the references
  int resized = 0;        //!< of them re-encoded smaller
  int tokens_before = 0;  //!< estimate_image_tokens over the images, before
  int tokens_after = 0;   //!< and after
};

//! Re-encodes image blocks smaller, aspect kept, until their estimated tokens fit token_budget
//! or every image is down to min_side; text blocks and labels are untouched. An image that does
//! not decode is left as it is.
ReferenceFit fit_reference_images(std::vector<Block>& blocks, int token_budget, int min_side = 256,
                                  int jpeg_quality = 85);

//! What a policy does to the references once, before the first request: a bounded policy with
//! a token budget fits them to kReferenceBudgetShare of it; other policies leave them.
ReferenceFit fit_references_for(const HistoryPolicy& policy, std::vector<Block>& blocks);

}  // namespace gptpolicy::context
