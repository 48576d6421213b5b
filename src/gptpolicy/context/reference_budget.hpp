// Reference images within a token budget: a three-view demonstration (42-48 images) costs about
// 18,000-20,000 input tokens at 640 x 480 alone, more than a bounded request can carry beside
// the live scene, so its pinned images are shown smaller (never dropped, never upscaled).
#pragma once

#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/context/history.hpp"

namespace gptpolicy::context {

//! Share of the bounded policy's token budget the references (text and images) may take.
inline constexpr double kReferenceBudgetShare = 0.5;
//! Share of it the recorded action rows of a Video + Action demonstration may take: a two-minute
//! demonstration sampled at 1 Hz carries about 5,000 tokens of rows (measured: 113 s, 5,128).
inline constexpr double kActionRowsBudgetShare = 0.15;
//! OpenAI's "low" detail shows the model a 512 x 512 rendering for 85 tokens, where "high"
//! costs 255 for one 512 px tile: an image no larger than this loses nothing at "low".
inline constexpr int kLowDetailSide = 512;

struct ReferenceFit {
  int images = 0;         //!< image blocks among the references
  int resized = 0;        //!< of them re-encoded smaller
  int tokens_before = 0;  //!< estimate_image_tokens over the images, before
  int tokens_after = 0;   //!< and after
  int low_detail = 0;     //!< images marked detail "low" (no side above kLowDetailSide)
  int text_tokens = 0;    //!< fit_references_for: estimated tokens of the reference text
};

//! Re-encodes image blocks smaller, aspect kept, until their estimated tokens fit token_budget
//! or every image is down to min_side; text blocks and labels are untouched. An image that does
//! not decode is left as it is. Every image no larger than kLowDetailSide is marked detail "low"
//! (before the estimates, so they count it).
ReferenceFit fit_reference_images(std::vector<Block>& blocks, int token_budget, int min_side = 256,
                                  int jpeg_quality = 85);

//! What a policy does to the references once, before the first request: a bounded policy with
//! a token budget fits the images to kReferenceBudgetShare of it less what the reference text
//! takes (never below a tenth of it, where min_side decides); other policies leave them.
ReferenceFit fit_references_for(const HistoryPolicy& policy, std::vector<Block>& blocks);

//! What a policy does to a Video + Action demonstration's rows before its blocks are made: a
//! bounded policy with a token budget thins them (fit_action_samples) to kActionRowsBudgetShare
//! of it. Returns the sample period the segments then have (0: left as they are).
double fit_action_samples_for(const HistoryPolicy& policy, Demonstration& demo);

}  // namespace gptpolicy::context
