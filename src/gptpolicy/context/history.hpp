// History policies (paper: "Online interaction history", "Provider-dependent behavior"): what of
// the interaction so far is sent with the next request. Reference inputs are always pinned.
#pragma once

#include <string>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::context {

struct HistoryPolicy {
  enum class Kind { full, live_window, summarize, stateless };
  Kind kind = Kind::full;
  int live_images = 8;     //!< live_window: observations whose images are kept
  int recent_turns = 20;   //!< summarize: exchanges kept verbatim after the summary
};

//! "full", "live-window K", "summarize N", "stateless"; throws std::invalid_argument.
HistoryPolicy parse_history_policy(const std::string& text);
std::string to_string(const HistoryPolicy& p);

//! The conversation as the policy sends it:
//! - full: unchanged;
//! - live_window: images of all but the last K live observations dropped, their text kept;
//! - summarize: exchanges before the last N replaced by one host-written summary of what was
//!   tried and what happened;
//! - stateless: pinned references and the current observation only (its envelope carries the
//!   previous result).
Conversation apply_history(const Conversation& conversation, const HistoryPolicy& policy);

}  // namespace gptpolicy::context
