#include "gptpolicy/context/conversation.hpp"

#include <fstream>
#include <sstream>
#include <stdexcept>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::context {

Block Block::make_text(std::string text, bool pinned) {
  Block b;
  b.kind = Kind::text;
  b.text = std::move(text);
  b.pinned = pinned;
  return b;
}

Block Block::make_image(std::vector<std::uint8_t> jpeg, std::string label, std::string source,
                        std::string camera, bool pinned, int width, int height) {
  Block b;
  b.kind = Kind::image;
  b.jpeg = std::move(jpeg);
  b.label = std::move(label);
  b.source = std::move(source);
  b.camera = std::move(camera);
  b.pinned = pinned;
  b.width = width;
  b.height = height;
  return b;
}

std::string load_system_prompt(const std::string& path) {
  const std::filesystem::path p =
      path.empty() ? asset_dir() / "prompts" / "system.md" : std::filesystem::path(path);
  std::ifstream in(p);
  if (!in) throw std::runtime_error("cannot open the system prompt " + p.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace gptpolicy::context
