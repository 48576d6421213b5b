// History policies (paper: "Online interaction history", "Provider-dependent behavior"): what of
// the interaction so far is sent with the next request. Reference inputs are always pinned.
#pragma once

#include <string>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::context {

//! Anthropic documents at most 100 images per API request; no policy sends more.
inline constexpr int kMaxImagesPerRequest = 100;
//! The default policy's budget of estimated input tokens per request (estimate_input_tokens);
//! below the 25,000 target so that the wire's JSON overhead still fits.
inline constexpr int kDefaultTokenBudget = 22000;

struct HistoryPolicy {
  enum class Kind { full, live_window, summarize, stateless, bounded };
  Kind kind = Kind::full;
  int live_images = 8;    //!< live_window, bounded: observations whose images are kept
  int recent_turns = 20;  //!< summarize, bounded: exchanges kept verbatim after the summary
  int token_budget = 0;   //!< bounded: estimated input tokens a request stays under (0: none)
  int max_images = kMaxImagesPerRequest;  //!< every policy: images per request at most
};

//! "bounded 8" with kDefaultTokenBudget: the pinned references, the last 8 observations with
//! their images and exchanges verbatim, older exchanges in one bounded summary, and fewer recent
//! images (then fewer verbatim exchanges) when a request would exceed the budget.
HistoryPolicy default_history_policy();

//! "full", "live-window K", "summarize N", "stateless", "bounded K [TOKENS]" (TOKENS 0: no
//! budget; omitted: kDefaultTokenBudget); throws std::invalid_argument.
HistoryPolicy parse_history_policy(const std::string& text);
std::string to_string(const HistoryPolicy& p);

//! What a policy did to one request (the runner records it).
struct HistoryReport {
  int images = 0;            //!< image blocks sent
  int images_capped = 0;     //!< image blocks dropped by the max_images cap
  int estimated_tokens = 0;  //!< estimate_input_tokens of the request
  bool over_budget = false;  //!< bounded: the budget is exceeded by what is never dropped
};

//! The conversation as the policy sends it:
//! - full: unchanged;
//! - live_window: images of all but the last K live observations dropped, their text kept;
//! - summarize: exchanges before the last N replaced by one host-written summary of what was
//!   tried and what happened;
//! - stateless: pinned references and the current observation only (its envelope carries the
//!   previous result);
//! - bounded: summarize K and live_window K, within token_budget (see default_history_policy).
//! Then, for every policy, the oldest images beyond max_images are dropped (live ones first).
Conversation apply_history(const Conversation& conversation, const HistoryPolicy& policy,
                           HistoryReport* report = nullptr);

//! Provider-neutral estimate of one image's input tokens: the larger of Anthropic's published
//! w h / 750 (at most 1600) and OpenAI's high-detail tiles (85 at detail "low"); 1600 when the
//! size is unknown.
int estimate_image_tokens(int width, int height, const std::string& detail = "");
//! Provider-neutral estimate of a request's input tokens: bytes / 4 of the system text, the
//! tool definitions, every text block and tool call, plus estimate_image_tokens per image (at its detail hint).
int estimate_input_tokens(const Conversation& conversation);

}  // namespace gptpolicy::context
