// The task input file of `gptpolicy run --input TASK.json` (schema in docs/run.md): the
// instruction, goal images, demonstrations (prepared directories or raw videos) with the mode
// they are shown in, and extra text, paths relative to the file. Untrusted input: every shape is
// handled, and an error names the entry ("demonstrations[1].path").
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "gptpolicy/context/demonstration.hpp"

namespace gptpolicy::context {

inline constexpr std::size_t kMaxTaskInputBytes = std::size_t{1} << 20;
inline constexpr std::size_t kMaxTaskInputEntries = 8;  //!< per list (goal images, demos)
inline constexpr std::size_t kMaxTaskInputTexts = 16;
inline constexpr std::size_t kMaxTaskInputTextBytes = 16 * 1024;  //!< instruction, one text

struct GoalImageInput {
  std::filesystem::path path;  //!< a PNG or JPEG file, resolved against the input's directory
  std::string caption;         //!< "" : the default caption
};

struct DemonstrationInput {
  //! A prepared demonstration (its directory or demo.json); empty for raw videos.
  std::filesystem::path path;
  //! Raw videos, top view first (prepared at episode set-up, agent/episode_setup.hpp); empty
  //! when path is set.
  std::vector<std::filesystem::path> videos;
  std::optional<std::filesystem::path> actions;  //!< action log of raw videos
  std::optional<DemoMode> mode;                  //!< how it is shown; absent: the condition's
  bool prepared() const { return !path.empty(); }
};

struct TaskInput {
  std::filesystem::path file;  //!< the input file itself
  std::string instruction;     //!< "" : the task's own (or the command line's)
  std::vector<std::string> texts;
  std::vector<GoalImageInput> goal_images;
  std::vector<DemonstrationInput> demonstrations;
};

//! An input that cannot be used: entry() is where ("demonstrations[1].path", "" for the file).
class TaskInputError : public std::runtime_error {
 public:
  TaskInputError(const std::filesystem::path& file, std::string entry, const std::string& why)
      : std::runtime_error(file.string() + ": " + (entry.empty() ? "" : entry + ": ") + why),
        entry_(std::move(entry)) {}
  const std::string& entry() const { return entry_; }

 private:
  std::string entry_;
};

//! Parses and checks the text (no file is touched); relative paths are resolved against
//! file's directory. Throws TaskInputError.
TaskInput parse_task_input(const std::string& text, const std::filesystem::path& file);
//! Reads the file (at most kMaxTaskInputBytes) and parses it; checks that every named file or
//! directory exists. Throws TaskInputError.
TaskInput read_task_input(const std::filesystem::path& file);

}  // namespace gptpolicy::context
