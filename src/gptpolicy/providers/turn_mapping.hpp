// The one walk over a context::Conversation's turns that every API adapter shares: which text
// and images a user turn carries, when a result answers a native call and when it goes back as
// user text, and in what order. Each adapter supplies only its wire shapes.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::providers {

class TurnShapes {
 public:
  virtual ~TurnShapes() = default;
  //! A text part of a user message.
  virtual nlohmann::json text_part(const std::string& text) const = 0;
  //! An image part of a user message (its caption comes before it as a text part).
  virtual nlohmann::json image_part(const context::Block& image) const = 0;
  //! A user message made of parts (never empty).
  virtual void user(nlohmann::json parts) = 0;
  //! An assistant text turn.
  virtual void assistant_text(const std::string& text) = 0;
  //! An assistant native tool call; turn.api_items came with it and go back before it.
  virtual void assistant_call(const context::Turn& turn) = 0;
  //! The result of the native call just before it.
  virtual void tool_result(const context::Turn& turn, const std::string& text) = 0;
};

//! Feeds the conversation's turns to shapes, in order.
void map_turns(const context::Conversation& conversation, TurnShapes& shapes);

//! Tool arguments as a JSON-encoded string (as OpenAI's APIs take them back).
std::string arguments_string(const nlohmann::json& arguments);
//! Tool arguments as an object (as Anthropic takes them back); {} when they are not one.
nlohmann::json arguments_object(const nlohmann::json& arguments);

//! Data URL of a JPEG block, and its base64 payload alone.
std::string jpeg_data_url(const context::Block& b);
std::string jpeg_base64(const context::Block& b);
//! The caption put before every image so the model knows its source and camera.
std::string image_caption(const context::Block& b);

}  // namespace gptpolicy::providers
