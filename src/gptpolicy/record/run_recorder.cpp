#include "gptpolicy/record/run_recorder.hpp"

#include <algorithm>
#include <cerrno>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <stdexcept>

namespace gptpolicy::record {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// The error text of errno, for a failed write.
std::string errno_text(int err) { return err ? std::strerror(err) : "short write"; }

// Strings from outside (a model's message, an API error) may hold invalid UTF-8, which a strict
// dump() refuses: the record replaces it rather than losing the file.
std::string pretty(const json& j) {
  return j.dump(2, ' ', false, json::error_handler_t::replace) + "\n";
}

// Writes path.tmp in full, flushes it and renames it over path; throws WriteError naming path.
void write_atomic(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  std::FILE* out = std::fopen(tmp.c_str(), "wb");
  if (!out) throw WriteError("cannot write " + tmp.string() + ": " + errno_text(errno));
  errno = 0;
  const bool written =
      std::fwrite(text.data(), 1, text.size(), out) == text.size() && std::fflush(out) == 0;
  const int err = errno;
  const bool closed = std::fclose(out) == 0;
  if (!written || !closed) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw WriteError("cannot write " + path.string() + ": " + errno_text(err ? err : errno));
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw WriteError("cannot write " + path.string() + ": " + ec.message());
}

// Writes bytes to path in full; throws WriteError naming path.
void write_file(const fs::path& path, const std::vector<std::uint8_t>& bytes) {
  std::FILE* out = std::fopen(path.c_str(), "wb");
  if (!out) throw WriteError("cannot write " + path.string() + ": " + errno_text(errno));
  errno = 0;
  const bool written =
      std::fwrite(bytes.data(), 1, bytes.size(), out) == bytes.size() && std::fflush(out) == 0;
  const int err = errno;
  const bool closed = std::fclose(out) == 0;
  if (!written || !closed)
    throw WriteError("cannot write " + path.string() + ": " + errno_text(err ? err : errno));
}

std::string zero_pad(int n, int width) {
  std::string s = std::to_string(n);
  return std::string(static_cast<size_t>(std::max(0, width - static_cast<int>(s.size()))), '0') + s;
}

bool secret_key(const std::string& key) {
  static const std::regex re("key|token|secret|authorization|password|bearer", std::regex::icase);
  return std::regex_search(key, re);
}

void add_numbers(json& totals, const json& call) {
  for (const auto& [k, v] : call.items())
    if (v.is_number() && k != "step") totals[k] = totals.value(k, 0.0) + v.get<double>();
}

}  // namespace

json RunRecorder::redact(const json& config) {
  if (config.is_object()) {
    json out = json::object();
    for (const auto& [k, v] : config.items())
      out[k] = secret_key(k) && !v.is_null() && !v.is_boolean() ? json("[redacted]") : redact(v);
    return out;
  }
  if (config.is_array()) {
    json out = json::array();
    for (const auto& v : config) out.push_back(redact(v));
    return out;
  }
  return config;
}

RunRecorder::RunRecorder(const fs::path& dir, const json& config, const json& protocol)
    : dir_(dir), start_(std::chrono::steady_clock::now()) {
  if (fs::exists(dir_) && !fs::is_empty(dir_))
    throw std::runtime_error("run directory " + dir_.string() + " exists and is not empty");
  fs::create_directories(dir_ / "frames");
  fs::create_directories(dir_ / "video");
  write_atomic(dir_ / "config.json", pretty(redact(config)));
  write_atomic(dir_ / "protocol.json", pretty(protocol));
  events_ = std::fopen((dir_ / "events.jsonl").c_str(), "ab");
  if (!events_) throw std::runtime_error("cannot open " + (dir_ / "events.jsonl").string());
  status({{"state", "running"}, {"outcome", "unlabeled"}, {"outcome_source", "none"},
          {"model_outcome", nullptr}, {"decisions", 0}, {"step", 0}});
  write_atomic(dir_ / "usage.json", pretty(json{{"calls", calls_}, {"totals", totals_}}));
}

RunRecorder::~RunRecorder() {
  if (events_) std::fclose(events_);
}

double RunRecorder::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunRecorder::event(json e) {
  e["t"] = elapsed_s();
  if (!e.contains("step")) e["step"] = status_.value("step", 0);
  const std::string line = e.dump(-1, ' ', false, json::error_handler_t::replace) + "\n";
  const fs::path path = dir_ / "events.jsonl";
  // After one failure the file may end in a cut line; nothing more is appended behind it.
  if (!write_error_.empty()) throw WriteError("events are no longer recorded: " + write_error_);
  errno = 0;
  if (std::fwrite(line.data(), 1, line.size(), events_) != line.size() || std::fflush(events_) != 0)
    fail("cannot write " + path.string() + ": " + errno_text(errno));
  // In the kernel's hands now: survives kill -9.
}

void RunRecorder::fail(const std::string& what) {
  if (write_error_.empty()) write_error_ = what;
  throw WriteError(what);
}

void RunRecorder::frame(int step, const std::string& camera, const std::vector<std::uint8_t>& jpeg,
                        FrameKind kind) {
  const std::string name =
      frame_prefix(step) + (kind == FrameKind::review ? "review-" : "") + camera + ".jpg";
  try {
    write_file(dir_ / "frames" / name, jpeg);
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::video_frame(const std::string& camera, const std::vector<std::uint8_t>& jpeg) {
  const fs::path parts = dir_ / "video" / ".parts" / camera;
  int& n = video_count_[camera];
  // A lost video part is a lost record too: it ends the run as a fault like any other write.
  try {
    std::error_code ec;
    if (n == 0 && !fs::create_directories(parts, ec) && ec)
      throw WriteError("cannot create " + parts.string() + ": " + ec.message());
    write_file(parts / (zero_pad(n++, 7) + ".jpg"), jpeg);
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::reference_text(const std::string& text) {
  references_.push_back({{"text", text}});
  try {
    write_atomic(dir_ / "references.json", pretty(references_));
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::reference_image(const std::string& label, const std::string& source,
                                  const std::string& camera,
                                  const std::vector<std::uint8_t>& jpeg) {
  std::string safe = label;
  for (char& c : safe)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_' && c != '-') c = '_';
  const std::string file = zero_pad(static_cast<int>(references_.size()), 2) + "-" + safe + ".jpg";
  try {
    std::error_code ec;
    if (!fs::create_directories(dir_ / "references", ec) && ec)
      throw WriteError("cannot create " + (dir_ / "references").string() + ": " + ec.message());
    write_file(dir_ / "references" / file, jpeg);
    references_.push_back(
        {{"label", label}, {"source", source}, {"camera", camera}, {"file", file}});
    write_atomic(dir_ / "references.json", pretty(references_));
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::usage(const json& call) {
  calls_.push_back(call);
  add_numbers(totals_, call);
  totals_["calls"] = static_cast<int>(calls_.size());
  try {
    write_atomic(dir_ / "usage.json", pretty(json{{"calls", calls_}, {"totals", totals_}}));
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::status(const json& fields) {
  for (const auto& [k, v] : fields.items()) status_[k] = v;
  status_["elapsed_s"] = elapsed_s();
  status_["usage"] = totals_;
  try {
    write_atomic(dir_ / "status.json", pretty(status_));
  } catch (const WriteError& e) {
    fail(e.what());
  }
}

void RunRecorder::finish(const json& final_status, double video_fps) {
  json s = final_status;
  s["state"] = "finished";
  if (!write_error_.empty()) s["record_error"] = write_error_;
  // The last status is written even after an earlier failure: it says what was lost.
  for (const auto& [k, v] : s.items()) status_[k] = v;
  status_["elapsed_s"] = elapsed_s();
  status_["usage"] = totals_;
  write_atomic(dir_ / "status.json", pretty(status_));
  if (video_fps > 0.0) {
    json videos = json::array();
    for (const auto& v : encode_videos(dir_, video_fps)) videos.push_back(v.to_json());
    if (!videos.empty()) {
      status_["videos"] = videos;
      write_atomic(dir_ / "status.json", pretty(status_));
    }
  }
  write_viewer(dir_);
}

std::string frame_prefix(int step) { return "step-" + zero_pad(step, 5) + "-"; }

std::vector<json> read_events(const fs::path& run) {
  std::vector<json> out;
  std::ifstream in(run / "events.jsonl");
  std::string line;
  while (std::getline(in, line)) {
    json j = json::parse(line, nullptr, false);
    // Only objects are events: a truncated, foreign or tampered line is skipped.
    if (j.is_object()) out.push_back(std::move(j));
  }
  return out;
}

std::optional<double> recorded_video_fps(const fs::path& run) {
  std::ifstream in(run / "config.json");
  const json config = json::parse(in, nullptr, false);
  if (!config.is_object() || !config.contains("video_fps") || !config["video_fps"].is_number())
    return std::nullopt;
  const double fps = config["video_fps"].get<double>();
  if (!(fps > 0.0) || fps > 1000.0) return std::nullopt;
  return fps;
}

json recover(const fs::path& run, std::optional<double> fps) {
  if (!fs::exists(run / "status.json")) throw std::runtime_error(run.string() + " is not a run directory");
  std::ifstream in(run / "status.json");
  json status = json::parse(in, nullptr, false);
  if (!status.is_object()) status = json::object();
  if (!fps) fps = recorded_video_fps(run);
  // Without a recorded rate the parts stay for a later `view --recover` that is given one.
  json errors = json::array();
  if (fps) {
    for (const auto& v : encode_videos(run, *fps))
      if (!v.ok) errors.push_back(v.to_json());
  } else if (fs::exists(run / "video" / ".parts")) {
    errors.push_back({{"error", "config.json records no valid video_fps; video parts kept"}});
  }
  if (!errors.empty() || status.contains("video_errors")) {
    status["video_errors"] = errors;
    write_atomic(run / "status.json", pretty(status));
  }
  if (const auto state = status.find("state"); state != status.end() && *state == "running") {
    status["state"] = "crashed";
    // A run left "running" was killed: an operator's interrupt finishes its record itself.
    const auto it = status.find("model_outcome");
    if (it == status.end() || !it->is_string()) status["model_outcome"] = "crashed";
    status["recovered"] = true;
    write_atomic(run / "status.json", pretty(status));
  }
  write_viewer(run);
  return status;
}

}  // namespace gptpolicy::record
