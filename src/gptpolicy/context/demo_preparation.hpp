// Turning raw demonstration videos (and an optional action log) into a prepared demonstration:
// candidates, keyframe selection (heuristic or model, cached), the selected images fitted to
// 1280 px and DIR/demo.json, written all at once or not at all (`gptpolicy demo prepare`,
// `gptpolicy demo record`; docs/keyframes.md).
#pragma once

#include <filesystem>
#include <iosfwd>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/context/demonstration.hpp"
#include "gptpolicy/context/keyframe_selection.hpp"

namespace gptpolicy::context {

//! One camera's video; the first view of a preparation is the top (or a human's only) view.
struct DemoView {
  std::string camera;  //!< "top", "left_wrist", ...
  std::filesystem::path file;
};

//! Reads a stages file ([{t_s, tool, note}], untrusted). Throws DemoError naming the entry.
std::vector<StageNote> load_stage_notes(const std::filesystem::path& file);

enum class SelectorKind { heuristic, model };
const char* to_string(SelectorKind k);  //!< "heuristic", "model"
//! Throws std::invalid_argument for anything else.
SelectorKind selector_kind_from_string(const std::string& text);

struct DemoPreparationOptions {
  std::vector<DemoView> views;                   //!< top first; at least one
  std::optional<std::filesystem::path> actions;  //!< action log (.jsonl or .csv)
  //! Video + Action aligns the log to the keyframes; Video keeps no numeric state (the log,
  //! when given, still adds candidates around its events).
  DemoMode mode = DemoMode::video;
  std::string source = "robot";   //!< "robot" or "human" (one view, no actions)
  std::string instruction;        //!< the task the demonstration shows
  std::string title;              //!< empty: from the top video's file stem
  std::string source_robot;       //!< embodiment of a robot demonstration ("yam", ...)
  std::vector<StageNote> stages;  //!< annotations for the heuristic selector

  SelectorKind selector = SelectorKind::heuristic;
  ModelCall model;        //!< required for the model selector
  std::string model_key;  //!< what identifies the model in the cache key ("openai-chat/gpt-x@url")
  SelectionSettings selection;
  CandidateOptions candidates;
  AlignmentOptions alignment;

  //! Where selections are cached; empty: no cache (see default_keyframe_cache_dir()).
  std::filesystem::path cache_dir;
  std::filesystem::path out;         //!< DIR: demo.json and images/ are written here
  bool overwrite = false;            //!< replace an existing DIR/demo.json
  std::ostream* progress = nullptr;  //!< a line per stage and window (nullptr: silent)
};

struct DemoPreparationResult {
  Demonstration demo;
  std::vector<std::string> warnings;  //!< partly decoded videos, unpaired views, log oddities
  bool cache_hit = false;             //!< the selection came from the cache
  int model_calls = 0;                //!< model requests made (0 on a cache hit)
};

//! Why a preparation stopped before anything was written.
enum class DemoPreparationErrorCode {
  invalid_options,   //!< a flag or option that cannot be used (names it)
  bad_video,         //!< unreadable, truncated, over the limits
  bad_actions,       //!< the action log or stages file
  selection_failed,  //!< the model's replies stayed invalid, or the provider failed
  write_failed,      //!< the output directory
};
const char* to_string(DemoPreparationErrorCode c);

class DemoPreparationError : public std::runtime_error {
 public:
  DemoPreparationError(DemoPreparationErrorCode code, const std::string& message)
      : std::runtime_error(message), code_(code) {}
  DemoPreparationErrorCode code() const { return code_; }

 private:
  DemoPreparationErrorCode code_;
};

//! Throws DemoPreparationError with a reason code for options that cannot work, before anything
//! is read or written.
void validate(const DemoPreparationOptions& options);

//! Prepares options.out: validates, indexes the videos, selects (or reads the cache), decodes
//! the keyframes at 1280 px, aligns the actions in Video + Action, and writes demo.json with its
//! images through a temporary directory renamed at the end, so a failure leaves no demo.json.
//! Throws DemoPreparationError.
DemoPreparationResult prepare_demonstration(const DemoPreparationOptions& options);

}  // namespace gptpolicy::context
