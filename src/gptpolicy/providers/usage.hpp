// Token budgeting and cost estimates: image tokens per provider before a request is sent, and
// cost from the editable price table configs/prices.json.
#pragma once

#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::providers {

//! Estimated input tokens of one image (Anthropic: w h / 750; OpenAI: 85 + 170 per 512 px tile
//! after fitting 2048 and scaling the short side to 768, or 85 at low detail).
int estimate_image_tokens(const std::string& api, int width, int height, const std::string& detail = "auto");

//! Sum over the image blocks of a conversation (dimensions read from the JPEG headers).
int estimate_conversation_image_tokens(const std::string& api, const context::Conversation& c,
                                       const std::string& detail = "auto");

//! Width and height from a JPEG's SOF marker, when present.
std::optional<std::pair<int, int>> jpeg_size(const std::vector<std::uint8_t>& jpeg);

//! Estimated cost (USD) of a call's usage {input_tokens, cached_tokens, output_tokens} for a
//! model in the price table, or nullopt when the model is not listed.
std::optional<double> estimate_cost(const nlohmann::json& prices, const std::string& model,
                                    const nlohmann::json& usage);

//! configs/prices.json (empty object when missing or broken).
const nlohmann::json& price_table();

}  // namespace gptpolicy::providers
