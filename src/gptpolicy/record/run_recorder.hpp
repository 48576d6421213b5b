// Run directories (ARCHITECTURE.md "Run directory"): config, protocol, append-only events,
// status, usage, frames, videos and the viewer. Everything is written as it happens, so a killed
// process leaves a readable record; `gptpolicy view --recover RUN` finishes what is left.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "gptpolicy/record/video_encoder.hpp"

namespace gptpolicy::record {

//! A write to the run directory failed (full disk, file size limit, I/O error): the record
//! would lose data, so the run must end as a fault. what() names the file and the error.
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

//! Whose frame a JPEG is: the decision's observation or the completion review's own.
enum class FrameKind { observation, review };

class RunRecorder {
 public:
  //! Creates dir (refuses a non-empty one), writes config.json (secrets redacted), protocol.json
  //! and status.json {"state": "running"}. Throws std::runtime_error naming the path.
  RunRecorder(const std::filesystem::path& dir, const nlohmann::json& config,
              const nlohmann::json& protocol);
  ~RunRecorder();
  RunRecorder(const RunRecorder&) = delete;
  RunRecorder& operator=(const RunRecorder&) = delete;

  const std::filesystem::path& dir() const { return dir_; }
  //! Appends {"type", "t", "step", ...} as one line and flushes it. Throws WriteError when the
  //! line cannot be written in full; after that every event() throws (the file ends at the
  //! last complete line before the failure, or a cut one that read_events skips).
  void event(nlohmann::json e);
  //! frames/step-NNNNN-<camera>.jpg, the bytes sent to the model; a review's frames are
  //! frames/step-NNNNN-review-<camera>.jpg. Throws WriteError.
  void frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
             FrameKind kind = FrameKind::observation);
  //! One video frame per camera, kept as JPEG parts until finish() encodes video/<camera>.mp4.
  void video_frame(const std::string& camera, const std::vector<std::uint8_t>& jpeg);
  //! What the model is given before the first observation, kept for the viewer: references.json
  //! lists texts and images in order; an image goes to references/NN-<label>.jpg.
  void reference_text(const std::string& text);
  void reference_image(const std::string& label, const std::string& source,
                       const std::string& camera, const std::vector<std::uint8_t>& jpeg);
  //! One provider call; usage.json is rewritten with calls and totals. Throws WriteError.
  void usage(const nlohmann::json& call);
  //! Merges fields into status.json (written atomically). Throws WriteError.
  void status(const nlohmann::json& fields);
  //! Final status (state finished; with record_error when a write failed), videos at fps
  //! (their results under "videos"), viewer.html. Writes status.json even after an earlier
  //! write failure; throws WriteError when that last write fails too.
  void finish(const nlohmann::json& final_status, double video_fps);
  //! The first write failure ("" when none).
  const std::string& write_error() const { return write_error_; }
  double elapsed_s() const;
  const nlohmann::json& usage_totals() const { return totals_; }

  //! config with every value under a key that names a secret replaced by "[redacted]".
  static nlohmann::json redact(const nlohmann::json& config);

 private:
  std::filesystem::path dir_;
  std::FILE* events_ = nullptr;
  std::chrono::steady_clock::time_point start_;
  nlohmann::json status_ = nlohmann::json::object();
  nlohmann::json calls_ = nlohmann::json::array();
  nlohmann::json totals_ = nlohmann::json::object();
  std::map<std::string, int> video_count_;
  nlohmann::json references_ = nlohmann::json::array();
  std::string write_error_;

  //! Remembers the first failure and throws it.
  [[noreturn]] void fail(const std::string& what);
};

//! "step-NNNNN-": the start of every frame file of a step.
std::string frame_prefix(int step);

//! Writes run/viewer.html from events.jsonl and frames/ (self-contained: images inline).
void write_viewer(const std::filesystem::path& run);

//! The frame rate the run recorded its video at (config.json "video_fps"), if it is valid.
std::optional<double> recorded_video_fps(const std::filesystem::path& run);

//! After a crash: encodes leftover video parts at fps (default: the run's own), keeping the parts
//! of any video that fails its check and listing them under "video_errors"; marks a "running"
//! status as state "crashed" and, when the loop had not ended, model_outcome "crashed" (an
//! operator's interrupt always finishes the record, so a run left running was killed); writes
//! the viewer. Returns the resulting status.
nlohmann::json recover(const std::filesystem::path& run, std::optional<double> fps = std::nullopt);

//! Reads events.jsonl: its JSON objects, skipping a truncated last line and any line that is not
//! an object.
std::vector<nlohmann::json> read_events(const std::filesystem::path& run);

}  // namespace gptpolicy::record
