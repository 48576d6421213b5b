#include "gptpolicy/providers/usage.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "gptpolicy/data_paths.hpp"

namespace gptpolicy::providers {

int estimate_image_tokens(const std::string& api, int width, int height,
                          const std::string& detail) {
  if (width <= 0 || height <= 0) return 0;
  if (api == "anthropic")
    return static_cast<int>(std::ceil(static_cast<double>(width) * height / 750.0));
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

std::string image_detail_for(const std::string& configured, const context::Block& block) {
  return configured == "auto" && !block.detail.empty() ? block.detail : configured;
}

int estimate_conversation_image_tokens(const std::string& api, const context::Conversation& c,
                                       const std::string& detail) {
  int total = 0;
  for (const auto& t : c.turns)
    for (const auto& b : t.blocks)
      if (b.kind == context::Block::Kind::image)
        total += estimate_image_tokens(api, b.width, b.height, image_detail_for(detail, b));
  return total;
}

namespace {

double number(const nlohmann::json& obj, const char* key, double fallback) {
  const auto it = obj.is_object() ? obj.find(key) : obj.end();
  return it != obj.end() && it->is_number() ? it->get<double>() : fallback;
}

}  // namespace

std::optional<double> estimate_cost(const nlohmann::json& prices, const std::string& model,
                                    const nlohmann::json& usage) {
  const auto models = prices.is_object() ? prices.find("models") : prices.end();
  if (models == prices.end() || !models->is_object()) return std::nullopt;
  const auto entry = models->find(model);
  if (entry == models->end() || !entry->is_object()) return std::nullopt;
  const auto& p = *entry;
  const double input = number(usage, "input_tokens", 0.0),
               cached = number(usage, "cached_tokens", 0.0),
               created = number(usage, "cache_creation_tokens", 0.0),
               output = number(usage, "output_tokens", 0.0);
  const double rate = number(p, "input", 0.0);
  // input_tokens is the whole input (the parsers make Anthropic's count so); cache reads and
  // cache writes are parts of it, each at its own rate.
  const double uncached = std::max(0.0, input - cached - created);
  return (uncached * rate + cached * number(p, "cached_input", rate) +
          created * number(p, "cache_write", rate) + output * number(p, "output", 0.0)) /
         1e6;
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
