#include "gptpolicy/context/history.hpp"

#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace gptpolicy::context {
namespace {

bool has_live_images(const Turn& t) {
  for (const auto& b : t.blocks)
    if (b.kind == Block::Kind::image && !b.pinned) return true;
  return false;
}

bool pinned_only(const Turn& t) {
  for (const auto& b : t.blocks)
    if (!b.pinned) return false;
  return !t.blocks.empty();
}

// One line per earlier exchange: the tool asked for and how it ended.
std::string summarize(const std::vector<Turn>& turns) {
  std::ostringstream s;
  s << "Summary of earlier steps (historical record, not pending commands):\n";
  int step = 0;
  for (const auto& t : turns) {
    if (t.role == Turn::Role::assistant) {
      std::string name = t.tool_name;
      if (name.empty() && !t.blocks.empty()) {
        // The model's own text: any JSON at all may be there.
        const auto j = nlohmann::json::parse(t.blocks[0].text, nullptr, false);
        const auto n = j.is_object() ? j.find("name") : j.end();
        name = j.is_object() && n != j.end() && n->is_string() ? n->get<std::string>()
                                                               : "(unparsed reply)";
      }
      s << "- step " << step++ << ": " << name;
    } else if (t.role == Turn::Role::tool && !t.blocks.empty()) {
      const auto j = nlohmann::json::parse(t.blocks[0].text, nullptr, false);
      if (j.is_object()) {
        const auto status = j.find("status"), reason = j.find("reason");
        s << " -> "
          << (status != j.end() && status->is_string() ? status->get<std::string>() : "?");
        if (reason != j.end() && reason->is_string())
          s << " (" << reason->get<std::string>() << ")";
      }
      s << "\n";
    }
  }
  return s.str();
}

}  // namespace

HistoryPolicy parse_history_policy(const std::string& text) {
  std::istringstream in(text);
  std::string kind;
  in >> kind;
  HistoryPolicy p;
  int n = -1;
  if (kind == "full")
    p.kind = HistoryPolicy::Kind::full;
  else if (kind == "stateless")
    p.kind = HistoryPolicy::Kind::stateless;
  else if (kind == "live-window")
    p.kind = HistoryPolicy::Kind::live_window;
  else if (kind == "summarize")
    p.kind = HistoryPolicy::Kind::summarize;
  else
    throw std::invalid_argument(
        "history policy must be full, live-window K, summarize N or stateless");
  if (p.kind == HistoryPolicy::Kind::live_window || p.kind == HistoryPolicy::Kind::summarize) {
    if (!(in >> n) || n < 1)
      throw std::invalid_argument(kind + " needs a positive count, e.g. \"" + kind + " 8\"");
    (p.kind == HistoryPolicy::Kind::live_window ? p.live_images : p.recent_turns) = n;
  }
  return p;
}

std::string to_string(const HistoryPolicy& p) {
  switch (p.kind) {
    case HistoryPolicy::Kind::full:
      return "full";
    case HistoryPolicy::Kind::stateless:
      return "stateless";
    case HistoryPolicy::Kind::live_window:
      return "live-window " + std::to_string(p.live_images);
    case HistoryPolicy::Kind::summarize:
      return "summarize " + std::to_string(p.recent_turns);
  }
  return "full";
}

Conversation apply_history(const Conversation& c, const HistoryPolicy& p) {
  if (p.kind == HistoryPolicy::Kind::full) return c;
  Conversation out = c;
  out.turns.clear();
  std::vector<Turn> pinned, rest;
  for (const auto& t : c.turns) (pinned_only(t) ? pinned : rest).push_back(t);
  for (const auto& t : pinned) out.turns.push_back(t);
  if (rest.empty()) return out;
  if (p.kind == HistoryPolicy::Kind::stateless) {
    out.turns.push_back(rest.back());
    return out;
  }
  if (p.kind == HistoryPolicy::Kind::live_window) {
    int seen = 0;
    for (auto it = rest.rbegin(); it != rest.rend(); ++it) {
      if (it->role != Turn::Role::user || !has_live_images(*it)) continue;
      if (++seen <= p.live_images) continue;
      std::vector<Block> kept;
      for (auto& b : it->blocks)
        if (b.kind == Block::Kind::text || b.pinned) kept.push_back(std::move(b));
      kept.push_back(Block::make_text("(older live images omitted)"));
      it->blocks = std::move(kept);
    }
    for (auto& t : rest) out.turns.push_back(std::move(t));
    return out;
  }
  // summarize: keep the last N user observations and everything after the first of them.
  size_t cut = 0;
  int users = 0;
  for (size_t i = rest.size(); i-- > 0;)
    if (rest[i].role == Turn::Role::user && ++users == p.recent_turns) {
      cut = i;
      break;
    }
  if (users < p.recent_turns || cut == 0) {
    for (auto& t : rest) out.turns.push_back(std::move(t));
    return out;
  }
  Turn summary;
  summary.role = Turn::Role::user;
  summary.blocks.push_back(
      Block::make_text(summarize({rest.begin(), rest.begin() + static_cast<long>(cut)})));
  out.turns.push_back(std::move(summary));
  for (size_t i = cut; i < rest.size(); ++i) out.turns.push_back(std::move(rest[i]));
  return out;
}

}  // namespace gptpolicy::context
