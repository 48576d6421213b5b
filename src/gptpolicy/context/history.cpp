#include "gptpolicy/context/history.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

namespace gptpolicy::context {
namespace {

using nlohmann::json;

// The summary lists this many latest steps one by one and counts the older ones, so that its
// size stays bounded however long the episode runs.
constexpr size_t kSummaryLines = 24;
constexpr size_t kNoteChars = 120;
const char* const kImagesOmitted = "(older live images omitted)";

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

// A string member of an object the model or the host wrote, "" when absent or of another type.
std::string string_field(const json& j, const char* key) {
  if (!j.is_object()) return "";
  const auto it = j.find(key);
  return it != j.end() && it->is_string() ? it->get<std::string>() : "";
}

struct StepLine {
  std::string tool, status = "?", reason, note;
};

// The tool asked for at each earlier exchange (with its note) and how it ended.
std::vector<StepLine> step_lines(const std::vector<Turn>& turns, size_t end) {
  std::vector<StepLine> lines;
  for (size_t i = 0; i < end; ++i) {
    const Turn& t = turns[i];
    if (t.role == Turn::Role::assistant) {
      StepLine line;
      json arguments = t.tool_arguments;
      line.tool = t.tool_name;
      if (line.tool.empty() && !t.blocks.empty()) {
        // The model's own text: any JSON at all may be there.
        const auto j = json::parse(t.blocks[0].text, nullptr, false);
        line.tool = string_field(j, "name");
        if (line.tool.empty()) line.tool = "(unparsed reply)";
        if (const auto a = j.is_object() ? j.find("arguments") : j.end(); a != j.end())
          arguments = *a;
      }
      if (arguments.is_string())
        arguments = json::parse(arguments.get<std::string>(), nullptr, false);
      line.note = string_field(arguments, "note");
      if (line.note.size() > kNoteChars) line.note = line.note.substr(0, kNoteChars) + "...";
      lines.push_back(std::move(line));
    } else if (t.role == Turn::Role::tool && !t.blocks.empty() && !lines.empty()) {
      const auto j = json::parse(t.blocks[0].text, nullptr, false);
      const std::string status = string_field(j, "status");
      if (!status.empty()) lines.back().status = status;
      lines.back().reason = string_field(j, "reason");
    }
  }
  return lines;
}

std::string summarize(const std::vector<Turn>& turns, size_t end) {
  const auto lines = step_lines(turns, end);
  std::ostringstream s;
  s << "Summary of earlier steps (historical record, not pending commands):\n";
  const size_t counted = lines.size() > kSummaryLines ? lines.size() - kSummaryLines : 0;
  if (counted > 0) {
    std::map<std::string, int> by_status;
    for (size_t i = 0; i < counted; ++i) ++by_status[lines[i].status];
    s << "- steps 0-" << counted - 1 << ": " << counted << " requests (";
    bool first = true;
    for (const auto& [status, n] : by_status) {
      s << (first ? "" : ", ") << n << " " << status;
      first = false;
    }
    s << ")\n";
  }
  for (size_t i = counted; i < lines.size(); ++i) {
    const StepLine& l = lines[i];
    s << "- step " << i << ": " << l.tool << " -> " << l.status;
    if (!l.reason.empty()) s << " (" << l.reason << ")";
    if (!l.note.empty()) s << "; note: " << l.note;
    s << "\n";
  }
  return s.str();
}

// Index of the K-th last user turn of rest when there is history before it, else 0.
size_t summary_cut(const std::vector<Turn>& rest, int keep) {
  int users = 0;
  for (size_t i = rest.size(); i-- > 0;)
    if (rest[i].role == Turn::Role::user && ++users == keep) return i;
  return 0;
}

// Replaces the live images of all but the last keep observations with one line.
void window_images(std::vector<Turn>& turns, size_t from, int keep) {
  int seen = 0;
  for (size_t i = turns.size(); i-- > from;) {
    Turn& t = turns[i];
    if (t.role != Turn::Role::user || !has_live_images(t)) continue;
    if (++seen <= keep) continue;
    std::vector<Block> kept;
    for (auto& b : t.blocks)
      if (b.kind == Block::Kind::text || b.pinned) kept.push_back(std::move(b));
    kept.push_back(Block::make_text(kImagesOmitted));
    t.blocks = std::move(kept);
  }
}

int count_images(const Conversation& c) {
  int n = 0;
  for (const auto& t : c.turns)
    for (const auto& b : t.blocks) n += b.kind == Block::Kind::image;
  return n;
}

// Drops the oldest images beyond the cap: older live ones, then references, then the current
// observation's; returns how many.
int cap_images(Conversation& c, int max_images) {
  int excess = count_images(c) - std::max(0, max_images);
  const int dropped = std::max(0, excess);
  size_t current = c.turns.size();
  for (size_t i = c.turns.size(); i-- > 0;)
    if (c.turns[i].role == Turn::Role::user && has_live_images(c.turns[i])) {
      current = i;
      break;
    }
  for (int pass = 0; pass < 3 && excess > 0; ++pass)
    for (size_t i = 0; i < c.turns.size() && excess > 0; ++i) {
      Turn& t = c.turns[i];
      std::vector<Block> kept;
      bool removed = false;
      for (auto& b : t.blocks) {
        const bool eligible = pass == 2 || (pass == 0 ? !b.pinned && i != current : b.pinned);
        if (excess > 0 && b.kind == Block::Kind::image && eligible) {
          --excess;
          removed = true;
          continue;
        }
        kept.push_back(std::move(b));
      }
      if (removed)
        kept.push_back(Block::make_text("(images omitted: at most " + std::to_string(max_images) +
                                        " images per request)"));
      t.blocks = std::move(kept);
    }
  return dropped;
}

// The policy proper, before the image cap.
Conversation shape(const Conversation& c, const HistoryPolicy& p, int keep_images, int keep_turns) {
  Conversation out;
  out.system = c.system;
  out.tools = c.tools;
  out.step = c.step;
  std::vector<Turn> rest;
  const Turn* last = nullptr;
  for (const auto& t : c.turns) {
    if (pinned_only(t))
      out.turns.push_back(t);
    else if (p.kind == HistoryPolicy::Kind::stateless)
      last = &t;  // only the last one stays
    else
      rest.push_back(t);
  }
  if (last) out.turns.push_back(*last);
  if (rest.empty()) return out;
  size_t cut = 0;
  if (p.kind == HistoryPolicy::Kind::summarize || p.kind == HistoryPolicy::Kind::bounded)
    cut = summary_cut(rest, keep_turns);
  if (cut > 0) {
    Turn summary;
    summary.role = Turn::Role::user;
    summary.blocks.push_back(Block::make_text(summarize(rest, cut)));
    out.turns.push_back(std::move(summary));
  }
  if (p.kind == HistoryPolicy::Kind::live_window || p.kind == HistoryPolicy::Kind::bounded)
    window_images(rest, cut, keep_images);
  for (size_t i = cut; i < rest.size(); ++i) out.turns.push_back(std::move(rest[i]));
  return out;
}

}  // namespace

HistoryPolicy default_history_policy() {
  HistoryPolicy p;
  p.kind = HistoryPolicy::Kind::bounded;
  p.live_images = 8;
  p.recent_turns = 8;
  p.token_budget = kDefaultTokenBudget;
  return p;
}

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
  else if (kind == "bounded")
    p.kind = HistoryPolicy::Kind::bounded;
  else
    throw std::invalid_argument(
        "history policy must be full, live-window K, summarize N, bounded K [TOKENS] or "
        "stateless");
  if (p.kind == HistoryPolicy::Kind::live_window || p.kind == HistoryPolicy::Kind::summarize ||
      p.kind == HistoryPolicy::Kind::bounded) {
    if (!(in >> n) || n < 1)
      throw std::invalid_argument(kind + " needs a positive count, e.g. \"" + kind + " 8\"");
    if (p.kind != HistoryPolicy::Kind::summarize) p.live_images = n;
    if (p.kind != HistoryPolicy::Kind::live_window) p.recent_turns = n;
  }
  if (p.kind == HistoryPolicy::Kind::bounded) {
    p.token_budget = kDefaultTokenBudget;
    long budget = 0;
    if (in >> budget) {
      if (budget < 0 || budget > 10'000'000)
        throw std::invalid_argument("bounded K TOKENS needs a token budget from 0 to 10000000");
      p.token_budget = static_cast<int>(budget);
    } else if (!in.eof()) {
      throw std::invalid_argument("bounded K TOKENS needs a token budget from 0 to 10000000");
    }
  }
  std::string extra;
  if (in.clear(), in >> extra)
    throw std::invalid_argument("unexpected \"" + extra + "\" after the history policy");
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
    case HistoryPolicy::Kind::bounded:
      return "bounded " + std::to_string(p.live_images) +
             (p.token_budget == kDefaultTokenBudget ? "" : " " + std::to_string(p.token_budget));
  }
  return "full";
}

Conversation apply_history(const Conversation& c, const HistoryPolicy& p, HistoryReport* report) {
  Conversation out;
  bool over = false;
  if (p.kind == HistoryPolicy::Kind::full) {
    out = c;
  } else if (p.kind != HistoryPolicy::Kind::bounded) {
    out = shape(c, p, p.live_images, p.recent_turns);
  } else {
    // Fewer recent images first, then fewer verbatim exchanges, until the request fits.
    for (int images = p.live_images, turns = p.recent_turns;;) {
      out = shape(c, p, images, turns);
      if (p.token_budget <= 0 || estimate_input_tokens(out) <= p.token_budget) break;
      if (images > 1)
        --images;
      else if (turns > 1)
        --turns;
      else {
        over = true;
        break;
      }
    }
  }
  const int capped = cap_images(out, p.max_images);
  if (report) {
    report->images = count_images(out);
    report->images_capped = capped;
    report->estimated_tokens = estimate_input_tokens(out);
    report->over_budget = over;
  }
  return out;
}

int estimate_image_tokens(int width, int height, const std::string& detail) {
  constexpr int kLargest = 1600;  // Anthropic resizes larger images to about this many tokens
  if (width <= 0 || height <= 0) return kLargest;
  const int anthropic =
      std::min(kLargest, static_cast<int>(std::ceil(static_cast<double>(width) * height / 750.0)));
  double w = width, h = height;
  const double fit = std::min(1.0, 2048.0 / std::max(w, h));
  w *= fit;
  h *= fit;
  if (const double shortest = std::min(w, h); shortest > 768.0) {
    w *= 768.0 / shortest;
    h *= 768.0 / shortest;
  }
  const int openai = detail == "low" ? 85
                                     : 85 + 170 * static_cast<int>(std::ceil(w / 512.0) *
                                                                   std::ceil(h / 512.0));
  return std::max(anthropic, openai);
}

int estimate_input_tokens(const Conversation& c) {
  size_t bytes =
      c.system.size() +
      (c.tools.is_null() ? 0 : c.tools.dump(-1, ' ', false, json::error_handler_t::replace).size());
  long images = 0;
  for (const auto& t : c.turns) {
    bytes += t.tool_name.size() + t.call_id.size();
    if (!t.tool_arguments.is_null())
      bytes += t.tool_arguments.dump(-1, ' ', false, json::error_handler_t::replace).size();
    for (const auto& b : t.blocks) {
      if (b.kind == Block::Kind::image)
        images += estimate_image_tokens(b.width, b.height, b.detail);
      else
        bytes += b.text.size();
    }
  }
  return static_cast<int>((bytes + 3) / 4 + images);
}

}  // namespace gptpolicy::context
