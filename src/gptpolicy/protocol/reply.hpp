// Finding the one JSON object in a model's text reply: bare, or inside one ```json fence.
#pragma once

#include <cstddef>
#include <string_view>

#include <nlohmann/json.hpp>

#include "gptpolicy/expected.hpp"
#include "gptpolicy/protocol/reason.hpp"

namespace gptpolicy::protocol {

//! Bounds that keep any input cheap to refuse (fuzzed: no crash, hang or unbounded growth).
struct ReplyLimits {
  std::size_t max_bytes = 1 << 20;  //!< longer replies are too_large
  int max_depth = 64;               //!< deeper nesting is too_deep, checked before parsing
};

//! The single JSON object in text, or why there is none (too_large, too_deep, malformed_json,
//! multiple_objects, text_outside_object, wrong_type for a non-object, non_finite for NaN).
Expected<nlohmann::json, Rejection> extract_object(std::string_view text,
                                                   const ReplyLimits& limits = {});

}  // namespace gptpolicy::protocol
