// The retained turns of an earlier run (`--history-from RUN`; paper F5, the Movable Exploration
// history): its observations with their camera images, the requests the model made and their
// outcomes, and the operator messages, in conversation order, framed as a historical record of
// an earlier episode, never as pending commands. Read from the run directory's events.jsonl and
// frames/step-NNNNN-<camera>.jpg, which are untrusted input.
#pragma once

#include <cstddef>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/context/conversation.hpp"

namespace gptpolicy::context {

struct RunHistoryLimits {
  std::size_t max_events_bytes = std::size_t{64} << 20;  //!< events.jsonl larger is refused
  std::size_t max_frame_bytes = std::size_t{8} << 20;    //!< a larger frame is left out
  int max_steps = 40;                      //!< earlier steps kept (the most recent ones)
  int max_image_steps = 8;                 //!< steps whose images are kept (the most recent ones)
  std::size_t max_text_bytes = 16 * 1024;  //!< one recorded text (request, result) at most
};

struct RunHistory {
  std::vector<Turn> turns;  //!< every block pinned: a reference, kept by every history policy
  std::string instruction;  //!< the earlier episode's instruction ("" when not recorded)
  int steps = 0;            //!< earlier steps shown
  int images = 0;           //!< image blocks shown
  std::vector<std::string> warnings;  //!< what was left out, and why
};

//! A run directory that cannot be read as history: names the file (and line) and why.
class RunHistoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! Loads RUN's retained turns. Throws RunHistoryError when events.jsonl is missing, too large,
//! holds a line that is not a JSON object (a cut last line, as a crash leaves, is skipped with a
//! warning), an event of a known type with a field of the wrong type, steps that go backwards, or
//! no observation at all. A missing, oversized or unreadable frame is a warning: that step is
//! shown with its text only.
RunHistory load_run_history(const std::filesystem::path& run, const RunHistoryLimits& limits = {});

}  // namespace gptpolicy::context
