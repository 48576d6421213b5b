#include "gptpolicy/context/demo_preparation.hpp"

#include <sys/types.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>

#include <cmath>
#include <fstream>
#include <ostream>
#include <set>
#include <sstream>

#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/perception/image.hpp"
#include "gptpolicy/perception/video.hpp"

namespace gptpolicy::context {
namespace {

using nlohmann::json;
using Code = DemoPreparationErrorCode;

[[noreturn]] void fail(Code code, const std::string& message) {
  throw DemoPreparationError(code, message);
}

bool valid_camera_name(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char ch : name)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-')) return false;
  return true;
}

std::string read_text_file(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void say(std::ostream* progress, const std::string& line) {
  if (progress) *progress << line << "\n" << std::flush;
}

std::string image_name(int keyframe, const std::string& camera) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "keyframe_%02d_", keyframe);
  return "images/" + std::string(buf) + camera + ".jpg";
}

// Everything a selection depends on; any change selects again.
json cache_identity(const DemoPreparationOptions& o, const std::vector<CandidateVideo>& videos,
                    const std::string& actions_hash, const KeyframeCandidates& candidates) {
  json views = json::array();
  for (const auto& v : videos)
    views.push_back({{"camera", v.camera}, {"hash", file_content_hash(v.index.file)}});
  json id = {{"version", 1},
             {"views", views},
             {"actions", actions_hash},
             {"instruction", o.instruction},
             {"selector", to_string(o.selector)},
             {"settings", o.selection.to_json()},
             {"candidates",
              {{"target_fps", o.candidates.target_fps},
               {"max_per_window", o.candidates.max_per_window},
               {"window_s", o.candidates.window_s},
               {"event_margin_s", o.candidates.event_margin_s},
               {"pairing_tolerance_s", o.candidates.pairing_tolerance_s},
               {"count", candidates.candidates.size()}}},
             {"log_time_at_video_start", o.alignment.log_time_at_video_start}};
  if (o.selector == SelectorKind::model) {
    id["model"] = o.model_key;
    const auto prompt = [](const std::string& path, const char* name) {
      return content_hash(read_text_file(path.empty() ? asset_dir() / "prompts" / name
                                                      : std::filesystem::path(path)));
    };
    id["prompts"] = {prompt(o.selection.p0a_path, "p0a.md"),
                     prompt(o.selection.p0b_path, "p0b.md")};
  } else {
    json notes = json::array();
    for (const auto& s : o.stages) notes.push_back({s.t_s, s.tool, s.note});
    id["stages"] = notes;
  }
  return id;
}

// Removes a directory it made unless released: a failed preparation leaves nothing behind.
struct TempDir {
  std::filesystem::path path;
  ~TempDir() {
    std::error_code ec;
    if (!path.empty()) std::filesystem::remove_all(path, ec);
  }
};

// Removes what an earlier preparation into the same directory left when it was killed (a
// Ctrl+C or SIGKILL skips the destructors): siblings "<prefix><pid>" whose process is gone.
void remove_abandoned(const std::filesystem::path& dir, const std::string& prefix) {
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string digits = name.substr(prefix.size());
    if (digits.empty() || digits.size() > 9 ||
        digits.find_first_not_of("0123456789") != std::string::npos)
      continue;
    const auto pid = static_cast<pid_t>(std::stol(digits));
    if (pid == ::getpid() || ::kill(pid, 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    std::filesystem::remove_all(e.path(), ignored);
  }
}

}  // namespace

const char* to_string(SelectorKind k) { return k == SelectorKind::model ? "model" : "heuristic"; }

SelectorKind selector_kind_from_string(const std::string& text) {
  if (text == "heuristic") return SelectorKind::heuristic;
  if (text == "model") return SelectorKind::model;
  throw std::invalid_argument("unknown keyframe selector '" + text + "' (heuristic or model)");
}

const char* to_string(DemoPreparationErrorCode c) {
  switch (c) {
    case Code::invalid_options:
      return "invalid_options";
    case Code::bad_video:
      return "bad_video";
    case Code::bad_actions:
      return "bad_actions";
    case Code::selection_failed:
      return "selection_failed";
    case Code::write_failed:
      return "write_failed";
  }
  return "unknown";
}

std::vector<StageNote> load_stage_notes(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DemoError(file, "(file)", "cannot be read");
  const json j = json::parse(read_text_file(file), nullptr, false);
  if (j.is_discarded()) throw DemoError(file, "(file)", "not JSON");
  if (!j.is_array()) throw DemoError(file, "(file)", "must be an array of {t_s, tool, note}");
  std::vector<StageNote> out;
  for (std::size_t i = 0; i < j.size(); ++i) {
    const std::string at = "[" + std::to_string(i) + "]";
    const json& e = j[i];
    if (!e.is_object()) throw DemoError(file, at, "must be an object");
    const auto t = e.find("t_s");
    if (t == e.end() || !t->is_number() || !std::isfinite(t->get<double>()))
      throw DemoError(file, at + ".t_s", "must be a finite number");
    StageNote n;
    n.t_s = t->get<double>();
    for (auto [key, field] : {std::pair{"tool", &n.tool}, {"note", &n.note}}) {
      const auto it = e.find(key);
      if (it == e.end() || it->is_null()) continue;
      if (!it->is_string()) throw DemoError(file, at + "." + key, "must be a string");
      *field = it->get<std::string>();
    }
    out.push_back(std::move(n));
  }
  return out;
}

void validate(const DemoPreparationOptions& o) {
  if (o.views.empty()) fail(Code::invalid_options, "no video given");
  std::set<std::string> cameras;
  for (const auto& v : o.views) {
    if (!valid_camera_name(v.camera))
      fail(Code::invalid_options, "camera name '" + v.camera +
                                      "' must be 1-64 letters, digits, '_' or '-' (" +
                                      v.file.string() + ")");
    if (!cameras.insert(v.camera).second)
      fail(Code::invalid_options, "camera '" + v.camera +
                                      "' is given twice; name the views with "
                                      "--camera NAME=FILE");
    if (!perception::is_video_file(v.file))
      fail(Code::invalid_options,
           v.file.string() + ": not a video file (.mp4 .mov .mkv .webm .avi .m4v)");
    std::error_code ec;
    if (!std::filesystem::is_regular_file(v.file, ec))
      fail(Code::bad_video, v.file.string() + ": no such file");
  }
  if (o.source != "robot" && o.source != "human")
    fail(Code::invalid_options, "source '" + o.source + "' must be human or robot");
  if (o.source == "human") {
    if (o.views.size() != 1)
      fail(Code::invalid_options, "a human demonstration has one view; " +
                                      std::to_string(o.views.size()) + " videos given");
    if (o.actions) fail(Code::invalid_options, "a human demonstration has no action log");
  }
  if (o.mode == DemoMode::video_action && !o.actions)
    fail(Code::invalid_options, "mode video+action needs an action log (--actions FILE)");
  if (o.actions) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(*o.actions, ec))
      fail(Code::bad_actions, o.actions->string() + ": no such file");
  }
  if (o.selector == SelectorKind::model && !o.model)
    fail(Code::invalid_options, "the model selector needs a model (--policy, --model)");
  if (static_cast<int>(o.views.size()) > kMaxDemoImages)
    fail(Code::invalid_options, "more views than a demonstration can hold");
  if (o.out.empty()) fail(Code::invalid_options, "no output directory (--out DIR)");
  std::error_code ec;
  if (std::filesystem::exists(o.out, ec) && !std::filesystem::is_directory(o.out, ec))
    fail(Code::invalid_options, o.out.string() + " exists and is not a directory");
  if (!o.overwrite && std::filesystem::exists(o.out / "demo.json", ec))
    fail(Code::invalid_options,
         (o.out / "demo.json").string() + " exists (use --force to replace it)");
}

DemoPreparationResult prepare_demonstration(const DemoPreparationOptions& o) {
  validate(o);
  DemoPreparationResult result;
  auto warn = [&](const std::string& w) {
    result.warnings.push_back(w);
    say(o.progress, "warning: " + w);
  };

  // The action log first: it is small, and its events shape the candidates.
  std::optional<ActionLog> log;
  std::string actions_hash;
  std::vector<double> events;
  if (o.actions) {
    try {
      log = load_action_log(*o.actions);
      actions_hash = file_content_hash(*o.actions);
    } catch (const std::exception& e) {
      fail(Code::bad_actions, e.what());
    }
    for (const auto& w : log->warnings) warn(o.actions->string() + ": " + w);
    for (double t : action_event_times(*log))
      events.push_back(t - o.alignment.log_time_at_video_start);
  }

  std::vector<CandidateVideo> videos;
  for (const auto& v : o.views) {
    try {
      say(o.progress, "video " + v.camera + ": indexing " + v.file.string());
      videos.push_back({v.camera, perception::index_video(v.file)});
    } catch (const std::exception& e) {
      fail(Code::bad_video, e.what());
    }
    for (const auto& w : videos.back().index.warnings)
      warn(v.file.string() + ": partly decoded, using the frames that decoded: " + w);
  }

  KeyframeCandidates candidates;
  try {
    candidates = make_keyframe_candidates(videos, events, o.candidates);
  } catch (const std::exception& e) {
    fail(Code::bad_video, e.what());
  }
  for (const auto& w : candidates.warnings) warn(w);
  {
    std::ostringstream line;
    line.precision(1);
    line << std::fixed << "keyframes: " << candidates.candidates.size() << " candidates in "
         << candidates.windows.size() << " window(s) over " << candidates.duration_s << " s";
    say(o.progress, line.str());
  }

  const KeyframeCache cache(o.cache_dir);
  std::string key;
  std::optional<KeyframeSelection> selection;
  if (!o.cache_dir.empty()) {
    try {
      key = KeyframeCache::key(cache_identity(o, videos, actions_hash, candidates));
      std::vector<std::string> cache_warnings;
      selection = cache.load(key, candidates, cache_warnings);
      for (const auto& w : cache_warnings) warn(w);
    } catch (const std::exception& e) {
      warn(std::string("keyframe cache not used: ") + e.what());
      key.clear();
    }
    if (selection) {
      result.cache_hit = true;
      say(o.progress, "keyframes: from the cache (" + cache.entry_path(key).string() + ")");
    }
  }

  const auto decoder = video_candidate_decoder(videos, candidates);
  if (!selection) {
    try {
      if (o.selector == SelectorKind::heuristic) {
        selection = select_keyframes_heuristic(candidates, decoder, o.stages, o.selection);
      } else {
        ModelSelectionStats stats;
        auto got = select_keyframes_by_model(candidates, decoder, o.model, o.instruction, o.stages,
                                             o.selection, o.progress, &stats);
        result.model_calls = stats.calls;
        if (!got)
          fail(Code::selection_failed,
               "keyframe selection (" + got.error().stage + "): " + got.error().message);
        selection = std::move(got).value();
      }
    } catch (const perception::VideoError& e) {
      fail(Code::bad_video, e.what());
    }
    if (!key.empty()) {
      std::vector<std::string> cache_warnings;
      cache.store(key, *selection, candidates, cache_warnings);
      for (const auto& w : cache_warnings) warn(w);
    }
  }
  say(o.progress, "keyframes: " + std::to_string(selection->keyframes.size()) + " selected (" +
                      selection->selector + ")");

  // The demonstration and its images, in a temporary directory beside the output.
  Demonstration demo;
  demo.source = o.source;
  demo.title = o.title.empty() ? o.views.front().file.stem().string() : o.title;
  demo.demonstrator = o.source;
  demo.summary = selection->summary;
  demo.source_robot = o.source == "robot" ? o.source_robot : "";
  if (o.source == "robot")
    demo.coordinate_frame =
        "Each arm's own base frame: +x forward, +y left, +z up; TCP at the calibrated grasp "
        "reference; quaternions in x, y, z, w order, absolute in the arm's base frame.";
  {
    std::ostringstream coverage;
    coverage.precision(1);
    coverage << std::fixed << candidates.duration_s << " s, " << o.views.size() << " view(s), "
             << selection->keyframes.size() << " keyframes selected by the " << selection->selector
             << " selector";
    demo.coverage = coverage.str();
  }
  if (!selection->keyframes.empty()) demo.outcome = selection->keyframes.back().result;
  for (const auto& v : o.views) demo.cameras.push_back(v.camera);

  std::error_code ec;
  auto out_abs = std::filesystem::absolute(o.out, ec).lexically_normal();
  if (out_abs.filename().empty()) out_abs = out_abs.parent_path();  // "DIR/"
  const auto parent = out_abs.parent_path();
  std::filesystem::create_directories(parent, ec);
  remove_abandoned(parent, "." + out_abs.filename().string() + ".prepare-");
  remove_abandoned(out_abs, "images.old-");
  TempDir tmp{parent /
              ("." + out_abs.filename().string() + ".prepare-" + std::to_string(::getpid()))};
  std::filesystem::remove_all(tmp.path, ec);
  if (!std::filesystem::create_directories(tmp.path / "images", ec))
    fail(Code::write_failed, tmp.path.string() + ": cannot be created: " + ec.message());

  std::vector<int> wanted;
  for (const auto& k : selection->keyframes) wanted.push_back(k.candidate);
  std::vector<CandidateImages> images;
  try {
    images = decoder(wanted, o.candidates.keyframe_side);
  } catch (const std::exception& e) {
    fail(Code::bad_video, e.what());
  }
  for (std::size_t i = 0; i < selection->keyframes.size(); ++i) {
    const auto& sk = selection->keyframes[i];
    const auto& cand = candidates.candidates.at(static_cast<std::size_t>(sk.candidate));
    Keyframe k;
    k.t_s = cand.t_s;
    k.stage = sk.stage;
    k.subtask = sk.subtask;
    k.observation = sk.observation;
    k.result = sk.result;
    k.roles = sk.roles;
    for (const auto& camera : demo.cameras) {
      const auto img = images[i].find(camera);
      const auto frame = cand.views.find(camera);
      if (img == images[i].end() || frame == cand.views.end()) continue;
      const auto name = image_name(static_cast<int>(i), camera);
      const auto bytes = perception::encode_jpeg(img->second, 90);
      std::ofstream out(tmp.path / name, std::ios::binary | std::ios::trunc);
      out.write(reinterpret_cast<const char*>(bytes.data()),
                static_cast<std::streamsize>(bytes.size()));
      out.flush();
      if (!out) fail(Code::write_failed, (tmp.path / name).string() + ": cannot be written");
      k.images[camera] = name;
      k.image_times_s[camera] = frame->second.t_s;
    }
    if (k.images.empty())
      fail(Code::bad_video, "keyframe at t=" + std::to_string(k.t_s) + " s has no decoded image");
    demo.keyframes.push_back(std::move(k));
  }

  if (o.mode == DemoMode::video_action && log) {
    try {
      align_actions(demo, *log, o.alignment);
    } catch (const std::exception& e) {
      fail(Code::bad_actions, e.what());
    }
  }

  // Written and read back in the temporary directory, then moved into place: demo.json last.
  try {
    save_demonstration(demo, tmp.path);
    demo = load_demonstration(tmp.path);
  } catch (const DemoError& e) {
    fail(Code::write_failed,
         std::string("the prepared demonstration does not validate: ") + e.what());
  } catch (const std::exception& e) {
    fail(Code::write_failed, e.what());
  }
  std::filesystem::create_directories(o.out, ec);
  if (ec) fail(Code::write_failed, o.out.string() + ": cannot be created: " + ec.message());
  std::filesystem::remove(o.out / "demo.json", ec);  // --force: the old one goes first
  const auto old_images = o.out / ("images.old-" + std::to_string(::getpid()));
  if (std::filesystem::exists(o.out / "images", ec)) {
    std::filesystem::rename(o.out / "images", old_images, ec);
    if (ec)
      fail(Code::write_failed,
           (o.out / "images").string() + ": cannot be replaced: " + ec.message());
  }
  std::filesystem::rename(tmp.path / "images", o.out / "images", ec);
  if (ec) fail(Code::write_failed, (o.out / "images").string() + ": " + ec.message());
  std::filesystem::rename(tmp.path / "demo.json", o.out / "demo.json", ec);
  if (ec) fail(Code::write_failed, (o.out / "demo.json").string() + ": " + ec.message());
  std::filesystem::remove_all(old_images, ec);
  demo.dir = o.out;
  say(o.progress, "demo: " + (o.out / "demo.json").string() + " (" +
                      std::to_string(demo.keyframes.size()) + " keyframes)");
  result.demo = std::move(demo);
  return result;
}

}  // namespace gptpolicy::context
