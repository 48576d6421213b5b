#include "gptpolicy/providers/turn_mapping.hpp"

#include "gptpolicy/base64.hpp"

namespace gptpolicy::providers {

using context::Block;
using context::Turn;
using nlohmann::json;

namespace {

std::string first_text(const Turn& t) { return t.blocks.empty() ? "" : t.blocks[0].text; }

}  // namespace

void map_turns(const context::Conversation& c, TurnShapes& shapes) {
  bool last_native = false;
  for (const auto& t : c.turns) {
    if (t.role == Turn::Role::user) {
      json parts = json::array();
      for (const auto& b : t.blocks) {
        if (b.kind == Block::Kind::text) {
          // Anthropic refuses empty text blocks; the others gain nothing from them.
          if (!b.text.empty()) parts.push_back(shapes.text_part(b.text));
        } else {
          parts.push_back(shapes.text_part(image_caption(b)));
          parts.push_back(shapes.image_part(b));
        }
      }
      if (!parts.empty()) shapes.user(std::move(parts));
    } else if (t.role == Turn::Role::assistant) {
      last_native = !t.tool_name.empty();
      if (last_native) {
        shapes.assistant_call(t);
      } else {
        const std::string text = first_text(t);
        shapes.assistant_text(text.empty() ? "(empty reply)" : text);
      }
    } else {
      const std::string text = first_text(t);
      if (last_native && !t.call_id.empty())
        shapes.tool_result(t, text);
      else
        shapes.user(json::array({shapes.text_part("Result of your previous reply: " + text)}));
      last_native = false;
    }
  }
}

std::string arguments_string(const json& a) {
  return a.is_string() ? a.get<std::string>()
         : a.is_null() ? "{}"
                       : a.dump(-1, ' ', false, json::error_handler_t::replace);
}

json arguments_object(const json& a) {
  json input = a;
  if (input.is_string()) input = json::parse(input.get<std::string>(), nullptr, false);
  return input.is_object() ? input : json::object();
}

std::string jpeg_base64(const Block& b) {
  return base64_encode({reinterpret_cast<const char*>(b.jpeg.data()), b.jpeg.size()});
}

std::string jpeg_data_url(const Block& b) { return "data:image/jpeg;base64," + jpeg_base64(b); }

std::string image_caption(const Block& b) {
  return "[image " + b.label + ": " + b.source + ", camera " + b.camera + "]";
}

}  // namespace gptpolicy::providers
