// Token budgeting and cost estimates: image tokens per provider before a request is sent, and
// cost from the editable price table configs/prices.json.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::providers {

//! Estimated input tokens of one image (Anthropic: w h / 750; OpenAI: 85 + 170 per 512 px tile
//! after fitting 2048 and scaling the short side to 768, or 85 at low detail).
int estimate_image_tokens(const std::string& api, int width, int height,
                          const std::string& detail = "auto");

//! The detail an image is sent and estimated at: the block's hint where the configured detail
//! is "auto" (the API's own choice), else the configured detail.
std::string image_detail_for(const std::string& configured, const context::Block& block);

//! Sum over the image blocks of a conversation (sizes as the encoder gave them, each block at
//! image_detail_for(detail, block)).
int estimate_conversation_image_tokens(const std::string& api, const context::Conversation& c,
                                       const std::string& detail = "auto");

//! Estimated cost (USD) of a call's usage {input_tokens (all input), cached_tokens (cache
//! reads), cache_creation_tokens (cache writes), output_tokens} for a model in the price table
//! ({input, cached_input, cache_write, output} per million), or nullopt when it is not listed.
std::optional<double> estimate_cost(const nlohmann::json& prices, const std::string& model,
                                    const nlohmann::json& usage);

//! configs/prices.json (empty object when missing or broken).
const nlohmann::json& price_table();

}  // namespace gptpolicy::providers
