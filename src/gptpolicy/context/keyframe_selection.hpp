// Choosing the keyframes of a demonstration among its candidates: offline by scene change,
// motion energy and action events (`heuristic`), or by a model through any provider (`model`:
// card P0a per window, then card P0b's global review), within min(24, 48 / views) frames and
// always keeping the first and last. Model replies are untrusted: parsed against the candidates
// supplied, with a reason for every refusal.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

#include "gptpolicy/context/conversation.hpp"
#include "gptpolicy/context/keyframe_candidates.hpp"
#include "gptpolicy/expected.hpp"

namespace gptpolicy::context {

//! One request to a model: the reply text, or why there is none. The CLI builds it from a
//! provider (context/ does not know providers/).
using ModelCall = std::function<Expected<std::string, std::string>(const Conversation&)>;

//! A note of the recording (`demo record` writes them as [{t_s, tool, note}]): the stage
//! annotation of the keyframes from its time on.
struct StageNote {
  double t_s = 0.0;  //!< demonstration video time
  std::string tool;
  std::string note;
};

//! Paper: at most 24 keyframes and 48 images, so min(24, 48 / views).
int keyframe_limit(int views);

struct SelectionSettings {
  int max_keyframes = 0;           //!< 0: keyframe_limit(views); never above it
  int heuristic_target = 14;       //!< frames the heuristic aims at (P0b: usually 12-16)
  double scene_change_min = 3.0;   //!< mean absolute difference (0..255) that counts as change
  int retries = 2;                 //!< new requests after an invalid reply, per window and review
  int max_review_images = 96;      //!< P0b request image cap (the APIs accept about 100)
  std::string p0a_path, p0b_path;  //!< prompt files (empty: assets/prompts/p0a.md, p0b.md)

  nlohmann::json to_json() const;  //!< the settings that change a selection (cache key)
};

struct SelectedKeyframe {
  int candidate = 0;  //!< index into KeyframeCandidates::candidates
  std::string stage, subtask, observation, result, reason;
  std::map<std::string, std::string> roles;  //!< "left", "right"
};

struct KeyframeSelection {
  std::string selector;  //!< "heuristic" or "model"
  std::string summary;
  std::vector<SelectedKeyframe> keyframes;  //!< chronological
};

nlohmann::json to_json(const KeyframeSelection& selection);

//! Why a reply (or a cache entry) is refused.
enum class SelectionRejectionReason {
  malformed_json,     //!< no single JSON object in the text
  wrong_type,         //!< a field of the wrong JSON type
  missing_field,      //!< summary, keyframes or index missing
  unknown_index,      //!< an index that was not among the candidates supplied
  not_chronological,  //!< indices not strictly increasing (a repeat included)
  too_many,           //!< more frames than the limit
  empty,              //!< no frame at all
  missing_required,   //!< the first or last frame of the sequence left out (review)
};
const char* to_string(SelectionRejectionReason r);

struct SelectionRejection {
  SelectionRejectionReason reason = SelectionRejectionReason::malformed_json;
  std::string message;
};

//! What a reply may contain.
struct ReplyRules {
  std::vector<int> allowed;  //!< candidate indices supplied, increasing
  int max_keyframes = 24;
  std::vector<int> required;  //!< indices that must be kept
};

//! The reply {summary, keyframes: [{index, stage, subtask, observation, roles, result, reason}]}
//! from a model's text (bare or fenced JSON). Null annotations read as empty; nothing throws.
Expected<KeyframeSelection, SelectionRejection> parse_selection_reply(std::string_view text,
                                                                      const ReplyRules& rules);

//! The JSON Schema a reply must match (sent to the model with the prompt).
nlohmann::json selection_output_schema(const ReplyRules& rules);

//! Heuristic selection: first and last candidates, the frames either side of action events,
//! the largest scene changes (the frame before and after each), then frames at equal steps of
//! cumulative motion energy up to the target; stage annotations from the nearest note before.
KeyframeSelection select_keyframes_heuristic(const KeyframeCandidates& candidates,
                                             const CandidateDecoder& decode,
                                             const std::vector<StageNote>& stages,
                                             const SelectionSettings& settings = {});

//! Failure of the model selector: the provider's error, or replies that stayed invalid.
struct ModelSelectionError {
  std::string stage;  //!< "window 2/5" or "review"
  std::string message;
};

struct ModelSelectionStats {
  int calls = 0;    //!< requests made
  int refused = 0;  //!< replies refused and retried
};

//! Model selection: card P0a on each window, then card P0b over the union (first and last
//! candidates added), keeping first and last within the limit. progress gets a line per window.
Expected<KeyframeSelection, ModelSelectionError> select_keyframes_by_model(
    const KeyframeCandidates& candidates, const CandidateDecoder& decode, const ModelCall& model,
    const std::string& instruction, const std::vector<StageNote>& stages,
    const SelectionSettings& settings = {}, std::ostream* progress = nullptr,
    ModelSelectionStats* stats = nullptr);

}  // namespace gptpolicy::context
