#include "gptpolicy/providers/usage.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::providers {

int estimate_image_tokens(const std::string& api, int width, int height, const std::string& detail) {
  if (width <= 0 || height <= 0) return 0;
  if (api == "anthropic") return static_cast<int>(std::ceil(static_cast<double>(width) * height / 750.0));
  if (detail == "low") return 85;
  double w = width, h = height;
  const double fit = std::min(1.0, 2048.0 / std::max(w, h));
  w *= fit;
  h *= fit;
  const double shortest = std::min(w, h);
  if (shortest > 768.0) {
    w *= 768.0 / shortest;
    h *= 768.0 / shortest;
  }
  const int tiles = static_cast<int>(std::ceil(w / 512.0) * std::ceil(h / 512.0));
  return 85 + 170 * tiles;
}

std::optional<std::pair<int, int>> jpeg_size(const std::vector<std::uint8_t>& j) {
  size_t i = 2;
  while (i + 9 < j.size()) {
    if (j[i] != 0xFF) return std::nullopt;
    const std::uint8_t marker = j[i + 1];
    const size_t len = static_cast<size_t>(j[i + 2]) << 8 | j[i + 3];
    if (marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC)
      return std::make_pair(static_cast<int>(j[i + 7]) << 8 | j[i + 8], static_cast<int>(j[i + 5]) << 8 | j[i + 6]);
    i += 2 + len;
  }
  return std::nullopt;
}

int estimate_conversation_image_tokens(const std::string& api, const context::Conversation& c,
                                       const std::string& detail) {
  int total = 0;
  for (const auto& t : c.turns)
    for (const auto& b : t.blocks)
      if (b.kind == context::Block::Kind::image)
        if (const auto size = jpeg_size(b.jpeg)) total += estimate_image_tokens(api, size->first, size->second, detail);
  return total;
}

std::optional<double> estimate_cost(const nlohmann::json& prices, const std::string& model,
                                    const nlohmann::json& usage) {
  const auto models = prices.value("models", nlohmann::json::object());
  if (!models.contains(model)) return std::nullopt;
  const auto& p = models[model];
  const double input = usage.value("input_tokens", 0.0), cached = usage.value("cached_tokens", 0.0),
               output = usage.value("output_tokens", 0.0);
  // Cached tokens are part of the input count in both vendors' reports.
  return ((input - cached) * p.value("input", 0.0) + cached * p.value("cached_input", p.value("input", 0.0)) +
          output * p.value("output", 0.0)) / 1e6;
}

const nlohmann::json& price_table() {
  static const nlohmann::json table = [] {
    std::ifstream in(config_dir() / "prices.json");
    auto j = nlohmann::json::parse(in, nullptr, false);
    return j.is_discarded() ? nlohmann::json::object() : j;
  }();
  return table;
}

}  // namespace gptpolicy::providers
