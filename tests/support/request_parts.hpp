// Finding blocks in a request flattened to its parts in order (text, or "<image>"): where the
// first part with a text is, how many contain it, where step N's F1 envelope is.
#pragma once

#include <string>
#include <vector>

namespace gptpolicy::test {

//! Index of the first part that starts with (or, contains) text; -1 when none.
inline long first_with(const std::vector<std::string>& parts, const std::string& text,
                       bool prefix = false) {
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (prefix ? parts[i].rfind(text, 0) == 0 : parts[i].find(text) != std::string::npos)
      return static_cast<long>(i);
  return -1;
}

inline int count_with(const std::vector<std::string>& parts, const std::string& text) {
  int n = 0;
  for (const auto& p : parts) n += p.find(text) != std::string::npos;
  return n;
}

//! The F1 envelope of a step.
inline long f1_of(const std::vector<std::string>& parts, int step) {
  for (std::size_t i = 0; i < parts.size(); ++i)
    if (parts[i].rfind("{", 0) == 0 &&
        parts[i].find("\"env_step\":" + std::to_string(step)) != std::string::npos)
      return static_cast<long>(i);
  return -1;
}

}  // namespace gptpolicy::test
