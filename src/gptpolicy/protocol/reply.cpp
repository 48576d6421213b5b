#include "gptpolicy/protocol/reply.hpp"

#include <string>
#include <vector>

namespace gptpolicy::protocol {
namespace {

using nlohmann::json;

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

bool blank(std::string_view s) {
  for (char c : s)
    if (!is_space(c)) return false;
  return true;
}

bool is_word_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

Unexpected<Rejection> reject(Reason r, std::string message) {
  return unexpected(Rejection{r, std::move(message), {}});
}

//! Start offsets of lines whose first non-blank characters are ```.
std::vector<size_t> fence_lines(std::string_view text) {
  std::vector<size_t> out;
  size_t line = 0;
  while (line <= text.size()) {
    size_t i = line;
    while (i < text.size() && (text[i] == ' ' || text[i] == '\t')) ++i;
    if (text.substr(i, 3) == "```") out.push_back(line);
    const size_t nl = text.find('\n', line);
    if (nl == std::string_view::npos) break;
    line = nl + 1;
  }
  return out;
}

struct Span {
  size_t begin, end;
  bool is_object;
};

struct Scan {
  std::vector<Span> spans;
  bool text_outside = false;
  bool unterminated = false;
  bool too_deep = false;
  bool non_finite_literal = false;
};

bool starts_non_finite_word(std::string_view s, size_t i) {
  if (i > 0 && is_word_char(s[i - 1])) return false;
  for (std::string_view w : {"NaN", "nan", "Infinity", "infinity", "inf", "Inf"}) {
    if (s.substr(i, w.size()) == w && (i + w.size() == s.size() || !is_word_char(s[i + w.size()])))
      return true;
  }
  return false;
}

// One linear pass: top-level value spans, nesting depth, and text between values.
Scan scan(std::string_view s, int max_depth) {
  Scan out;
  int depth = 0;
  bool in_string = false, escape = false;
  size_t start = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (depth == 0) {
      if (c == '{' || c == '[') {
        start = i;
        depth = 1;
      } else if (!is_space(c)) {
        out.text_outside = true;
      }
      continue;
    }
    if (in_string) {
      if (escape) escape = false;
      else if (c == '\\') escape = true;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '{' || c == '[') {
      if (++depth > max_depth) {
        out.too_deep = true;
        return out;
      }
    } else if (c == '}' || c == ']') {
      if (--depth == 0) out.spans.push_back({start, i + 1, s[start] == '{'});
    } else if (!out.non_finite_literal && (c == 'N' || c == 'n' || c == 'I' || c == 'i') &&
               starts_non_finite_word(s, i)) {
      out.non_finite_literal = true;
    }
  }
  out.unterminated = depth > 0;
  return out;
}

}  // namespace

Expected<json, Rejection> extract_object(std::string_view text, const ReplyLimits& limits) {
  if (text.size() > limits.max_bytes)
    return reject(Reason::too_large, "reply is " + std::to_string(text.size()) +
                                         " bytes; the limit is " +
                                         std::to_string(limits.max_bytes) + " bytes");
  if (blank(text))
    return reject(Reason::malformed_json,
                  "empty reply; send one JSON object {\"name\": ..., \"arguments\": {...}}");

  std::string_view body = text;
  const auto fences = fence_lines(text);
  if (fences.size() >= 4)
    return reject(Reason::multiple_objects,
                  "found " + std::to_string(fences.size() / 2) +
                      " fenced blocks; send exactly one tool call per reply");
  if (fences.size() == 1 || fences.size() == 3)
    return reject(Reason::malformed_json, "unterminated ``` code fence");
  if (fences.size() == 2) {
    const size_t open_end = text.find('\n', fences[0]);
    if (open_end == std::string_view::npos || open_end >= fences[1])
      return reject(Reason::malformed_json, "code fence has no content");
    size_t close_end = text.find('\n', fences[1]);
    if (close_end == std::string_view::npos) close_end = text.size();
    const std::string_view before = text.substr(0, fences[0]);
    std::string_view close_line = text.substr(fences[1], close_end - fences[1]);
    const size_t ticks = close_line.find("```");
    close_line.remove_prefix(ticks + 3);
    const std::string_view after = text.substr(close_end);
    if (!blank(before) || !blank(close_line) || !blank(after))
      return reject(Reason::text_outside_object,
                    "text outside the fenced JSON block; reply with the JSON object only");
    body = text.substr(open_end + 1, fences[1] - open_end - 1);
  }

  const Scan sc = scan(body, limits.max_depth);
  if (sc.too_deep)
    return reject(Reason::too_deep,
                  "JSON nested deeper than " + std::to_string(limits.max_depth) + " levels");
  if (sc.spans.size() > 1 || (sc.spans.size() == 1 && sc.unterminated))
    return reject(Reason::multiple_objects,
                  "found several JSON values; send exactly one tool call per reply");
  if (sc.spans.empty()) {
    if (sc.unterminated)
      return reject(Reason::malformed_json, "unterminated JSON object: a closing brace is missing");
    return reject(Reason::malformed_json,
                  "no JSON object found; send one object {\"name\": ..., \"arguments\": {...}}");
  }
  if (sc.text_outside)
    return reject(Reason::text_outside_object,
                  "text outside the JSON object; reply with the object only, no prose or Markdown");
  const Span& span = sc.spans.front();
  const std::string_view json_text = body.substr(span.begin, span.end - span.begin);
  json parsed;
  try {
    parsed = json::parse(json_text.begin(), json_text.end());
  } catch (const json::out_of_range&) {
    // nlohmann refuses numbers that overflow a double (406).
    return reject(Reason::non_finite, "a number overflows a double; give finite numbers");
  } catch (const json::parse_error& e) {
    if (sc.non_finite_literal)
      return reject(Reason::non_finite,
                    "NaN and Infinity are not JSON numbers; give finite numbers");
    // nlohmann's message names the byte and the token it did not expect.
    std::string what = e.what();
    const size_t colon = what.find("parse error");
    return reject(Reason::malformed_json,
                  "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon)));
  } catch (const json::exception& e) {
    return reject(Reason::malformed_json, std::string("invalid JSON: ") + e.what());
  }
  if (!span.is_object)
    return reject(Reason::wrong_type,
                  "the reply is a JSON array; send one object {\"name\": ..., \"arguments\": {...}}");
  return parsed;
}

}  // namespace gptpolicy::protocol
