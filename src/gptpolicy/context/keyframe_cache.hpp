// Keyframe selections cached by what decides them: the content of the videos and the action
// log, the instruction, and the selector and its settings. One JSON file per key, written
// atomically; an entry that does not parse is ignored with a warning and written again.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "gptpolicy/context/keyframe_selection.hpp"

namespace gptpolicy::context {

//! $XDG_CACHE_HOME/gptpolicy/keyframes, else ~/.cache/gptpolicy/keyframes (empty without HOME).
std::filesystem::path default_keyframe_cache_dir();

//! A 128-bit content hash of a file as 32 hex digits (not cryptographic; a cache key only).
//! Throws std::runtime_error naming the file when it cannot be read.
std::string file_content_hash(const std::filesystem::path& file);
//! The same hash of bytes.
std::string content_hash(std::string_view bytes);

class KeyframeCache {
 public:
  explicit KeyframeCache(std::filesystem::path dir) : dir_(std::move(dir)) {}

  //! The key of an identity (any JSON that names everything a selection depends on).
  static std::string key(const nlohmann::json& identity);

  //! The cached selection, checked against the candidates it was made from (count and times);
  //! std::nullopt when absent, or when corrupt (then a warning is added).
  std::optional<KeyframeSelection> load(const std::string& key,
                                        const KeyframeCandidates& candidates,
                                        std::vector<std::string>& warnings) const;
  //! Writes the entry through a temporary file renamed; a failure is a warning, not an error.
  void store(const std::string& key, const KeyframeSelection& selection,
             const KeyframeCandidates& candidates, std::vector<std::string>& warnings) const;

  std::filesystem::path entry_path(const std::string& key) const;

 private:
  std::filesystem::path dir_;
};

//! A selection from JSON written by to_json (untrusted: the cache may be tampered with).
Expected<KeyframeSelection, SelectionRejection> selection_from_json(
    const nlohmann::json& j, const KeyframeCandidates& candidates);

}  // namespace gptpolicy::context
