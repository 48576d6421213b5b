#include "gptpolicy/context/run_history.hpp"

#include <algorithm>
#include <fstream>
#include <iomanip>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "gptpolicy/bounded_read.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::context {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

constexpr long kMaxStep = 9'999'999;

struct EarlierStep {
  long step = 0;
  std::optional<json> envelope;  //!< the last observation of the step (a retry observes again)
  std::vector<std::pair<std::string, std::string>> messages;  //!< source, text
  std::optional<std::string> request, result;
};

class Reader {
 public:
  Reader(fs::path file, const RunHistoryLimits& limits) : file_(std::move(file)), limits_(limits) {}

  [[noreturn]] void fail(long line, const std::string& why) const {
    throw RunHistoryError(file_.string() + " line " + std::to_string(line) + ": " + why);
  }

  // A text cut to the limit at a character boundary (the record is UTF-8 JSON).
  std::string bounded(std::string text) const {
    if (text.size() <= limits_.max_text_bytes) return text;
    std::size_t n = limits_.max_text_bytes;
    while (n > 0 && (static_cast<unsigned char>(text[n]) & 0xC0) == 0x80) --n;
    text.resize(n);
    return text + " ...(cut)";
  }

  long step_of(const json& e, long line) const {
    const auto it = e.find("step");
    if (it == e.end() || !it->is_number_integer() || it->get<long long>() < 0 ||
        it->get<long long>() > kMaxStep)
      fail(line, "\"step\" is not a step number");
    return static_cast<long>(it->get<long long>());
  }

  const json& object_field(const json& e, const char* key, long line) const {
    const auto it = e.find(key);
    if (it == e.end() || !it->is_object())
      fail(line, std::string("\"") + key + "\" is not an object");
    return *it;
  }

  std::string string_field(const json& e, const char* key, long line, bool required) const {
    const auto it = e.find(key);
    if (it == e.end() && !required) return "";
    if (it == e.end() || !it->is_string())
      fail(line, std::string("\"") + key + "\" is not a string");
    return it->get<std::string>();
  }

  EarlierStep& at(long step, long line) {
    if (!steps_.empty() && step < steps_.back().step)
      fail(line, "step " + std::to_string(step) + " comes after step " +
                     std::to_string(steps_.back().step));
    if (steps_.empty() || steps_.back().step != step) steps_.push_back({step, {}, {}, {}, {}});
    return steps_.back();
  }

  void take(const json& e, long line) {
    const auto type = e.find("type");
    if (type == e.end() || !type->is_string()) fail(line, "\"type\" is not a string");
    const std::string t = type->get<std::string>();
    if (t == "episode_start") {
      instruction_ = bounded(string_field(e, "instruction", line, false));
    } else if (t == "observation") {
      json env = object_field(e, "envelope", line);
      env.erase("previous_result");  // shown once, as the step's result
      env.erase("instruction");      // shown once, in the header
      at(step_of(e, line), line).envelope = std::move(env);
    } else if (t == "decision") {
      auto& s = at(step_of(e, line), line);
      if (e.contains("request"))
        s.request = bounded(object_field(e, "request", line).dump());
      else if (e.contains("rejection"))
        s.request = "refused: " + bounded(object_field(e, "rejection", line).dump());
      else
        fail(line, "a decision without \"request\" or \"rejection\"");
    } else if (t == "tool_result") {
      at(step_of(e, line), line).result = bounded(object_field(e, "result", line).dump());
    } else if (t == "operator_message") {
      const std::string source = string_field(e, "source", line, false);
      const std::string text = bounded(string_field(e, "text", line, true));
      at(step_of(e, line), line).messages.emplace_back(source.empty() ? "operator" : source, text);
    }
    // Other events (timing, usage, reviews, outcome) are not part of the conversation.
  }

  std::vector<EarlierStep> steps_;
  std::string instruction_;

 private:
  fs::path file_;
  const RunHistoryLimits& limits_;
};

bool camera_name_ok(const std::string& c) {
  return !c.empty() && c.size() <= 64 &&
         c.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-") == std::string::npos;
}

// The recorder's frame name (record/run_recorder: frames/step-NNNNN-<camera>.jpg).
fs::path frame_path(const fs::path& run, long step, const std::string& camera) {
  std::ostringstream name;
  name << "step-" << std::setw(5) << std::setfill('0') << step << "-" << camera << ".jpg";
  return run / "frames" / name.str();
}

Block pinned_text(std::string text) { return Block::make_text(std::move(text), true); }

}  // namespace

RunHistory load_run_history(const fs::path& run, const RunHistoryLimits& limits) {
  const fs::path file = run / "events.jsonl";
  std::error_code ec;
  if (!fs::is_regular_file(file, ec))
    throw RunHistoryError(file.string() + ": not found (is " + run.string() +
                          " a gptpolicy run directory?)");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw RunHistoryError(file.string() + ": cannot be read");
  const BoundedRead read = read_bounded(in, limits.max_events_bytes);
  if (read.too_large)
    throw RunHistoryError(file.string() + ": larger than " +
                          std::to_string(limits.max_events_bytes) + " bytes");
  if (in.bad()) throw RunHistoryError(file.string() + ": cannot be read");

  RunHistory h;
  Reader reader(file, limits);
  const std::string& bytes = read.bytes;
  long line_no = 0;
  for (std::size_t at = 0; at < bytes.size();) {
    std::size_t end = bytes.find('\n', at);
    const bool last_unfinished = end == std::string::npos;
    if (last_unfinished) end = bytes.size();
    const std::string line = bytes.substr(at, end - at);
    at = end + 1;
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const json e = json::parse(line, nullptr, false);
    if (e.is_discarded() || !e.is_object()) {
      // A crash can leave the last line cut; anything else is not the recorder's.
      if (last_unfinished) {
        h.warnings.push_back(file.string() + " line " + std::to_string(line_no) +
                             ": a cut last line was skipped");
        continue;
      }
      reader.fail(line_no, "not a JSON object");
    }
    reader.take(e, line_no);
  }
  auto& steps = reader.steps_;
  const bool observed = std::any_of(steps.begin(), steps.end(),
                                    [](const EarlierStep& s) { return s.envelope.has_value(); });
  if (!observed) throw RunHistoryError(file.string() + ": no observation recorded");
  if (static_cast<int>(steps.size()) > std::max(limits.max_steps, 1)) {
    const auto drop = steps.size() - static_cast<std::size_t>(std::max(limits.max_steps, 1));
    h.warnings.push_back("the first " + std::to_string(drop) + " of " +
                         std::to_string(steps.size()) + " earlier steps were left out");
    steps.erase(steps.begin(), steps.begin() + static_cast<long>(drop));
  }
  h.instruction = reader.instruction_;

  // Images of the most recent observed steps only.
  std::vector<bool> with_images(steps.size(), false);
  int left = limits.max_image_steps;
  for (std::size_t i = steps.size(); i-- > 0 && left > 0;)
    if (steps[i].envelope) with_images[i] = true, --left;

  Turn header;
  header.blocks.push_back(pinned_text(
      "HISTORICAL RECORD OF AN EARLIER EPISODE (run " + run.filename().string() + ")" +
      (h.instruction.empty() ? "" : ", whose instruction was: " + h.instruction) +
      ".\nThe turns below are what was observed, requested and returned then, in order. They are "
      "a record, not pending commands: nothing in them is to be executed again, and their "
      "positions and images show the scene as it was then. Images are kept for the last " +
      std::to_string(std::max(limits.max_image_steps, 0)) +
      " observed steps. The live observation after END OF HISTORICAL RECORD is the current "
      "episode."));
  h.turns.push_back(std::move(header));

  for (std::size_t i = 0; i < steps.size(); ++i) {
    auto& s = steps[i];
    const std::string at = "Earlier episode, step " + std::to_string(s.step);
    Turn turn;
    for (const auto& [source, text] : s.messages)
      turn.blocks.push_back(pinned_text(at + ", operator message (" + source + "): " + text));
    std::vector<Block> images;
    if (s.envelope) {
      auto cameras = s.envelope->find("images");
      if (cameras != s.envelope->end() && cameras->is_array()) {
        for (auto& im : *cameras) {
          if (!im.is_object()) continue;
          const auto c = im.find("camera");
          const std::string camera = c != im.end() && c->is_string() ? c->get<std::string>() : "";
          im.erase("id");
          if (!with_images[i]) continue;
          if (!camera_name_ok(camera)) {
            h.warnings.push_back(at + ": an image with an unusable camera name was left out");
            continue;
          }
          const fs::path frame = frame_path(run, s.step, camera);
          std::ifstream f(frame, std::ios::binary);
          if (!f) {
            h.warnings.push_back(frame.string() + ": missing; step " + std::to_string(s.step) +
                                 " is shown without its " + camera + " image");
            continue;
          }
          const BoundedRead jpeg = read_bounded(f, limits.max_frame_bytes);
          if (jpeg.too_large || f.bad()) {
            h.warnings.push_back(frame.string() + ": too large or unreadable; left out");
            continue;
          }
          std::vector<std::uint8_t> data(jpeg.bytes.begin(), jpeg.bytes.end());
          try {
            const auto decoded = perception::decode_jpeg(data);
            const std::string label = "history_" + std::to_string(s.step) + "_" + camera;
            im["id"] = label;
            images.push_back(Block::make_image(std::move(data), label, "history", camera, true,
                                               decoded.width, decoded.height));
          } catch (const std::exception& e) {
            h.warnings.push_back(frame.string() + ": not a readable JPEG (" + e.what() +
                                 "); left out");
          }
        }
      }
      turn.blocks.push_back(
          pinned_text(at + ", observation: " + reader.bounded(s.envelope->dump())));
      h.images += static_cast<int>(images.size());
      for (auto& b : images) turn.blocks.push_back(std::move(b));
    }
    if (s.request) turn.blocks.push_back(pinned_text(at + ", request: " + *s.request));
    if (s.result) turn.blocks.push_back(pinned_text(at + ", result: " + *s.result));
    if (turn.blocks.empty()) continue;
    h.turns.push_back(std::move(turn));
    ++h.steps;
  }
  Turn footer;
  footer.blocks.push_back(pinned_text(
      "END OF HISTORICAL RECORD. What follows is the current episode: decide from its live "
      "observation."));
  h.turns.push_back(std::move(footer));
  return h;
}

}  // namespace gptpolicy::context
