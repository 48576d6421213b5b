// Provider-neutral conversation: system instructions, the tool catalog, and turns made of text
// and JPEG image blocks labelled by source and camera. Providers turn it into their wire shapes.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace gptpolicy::context {

struct Block {
  enum class Kind { text, image };
  Kind kind = Kind::text;
  std::string text;                //!< text blocks
  std::vector<std::uint8_t> jpeg;  //!< image blocks
  std::string label;               //!< image id the text refers to ("live_top")
  std::string source;              //!< "live", "goal", "demonstration"
  std::string camera;              //!< "top", "left_wrist", ...
  bool pinned = false;             //!< reference input kept by every history policy
  int width = 0, height = 0;       //!< image size as encoded (0: unknown)
  //! Image detail hint for APIs that have one ("low"; empty: the configured detail). A hint
  //! applies only where the configured detail is "auto" (see providers::image_detail_for).
  std::string detail;

  static Block make_text(std::string text, bool pinned = false);
  //! An image block; width and height are the encoder's, for token budgets.
  static Block make_image(std::vector<std::uint8_t> jpeg, std::string label, std::string source,
                          std::string camera, bool pinned = false, int width = 0, int height = 0);
};

struct Turn {
  enum class Role { user, assistant, tool };
  Role role = Role::user;
  std::vector<Block> blocks;
  std::string call_id;            //!< assistant tool call / tool result linkage
  std::string tool_name;          //!< assistant native tool call name
  nlohmann::json tool_arguments;  //!< assistant native tool call arguments, as the API gave them
  bool is_error = false;          //!< tool result of a refused request
  //! Items the API returned with this call and asks to get back (reasoning, thinking blocks).
  nlohmann::json api_items = nlohmann::json::array();
};

struct Conversation {
  std::string system;
  nlohmann::json tools;  //!< [{name, description, parameters}] from the catalog
  std::vector<Turn> turns;
  int step = 0;  //!< decision index of the pending request
};

//! The system prompt text (assets/prompts/system.md unless path is given).
std::string load_system_prompt(const std::string& path = "");

}  // namespace gptpolicy::context
