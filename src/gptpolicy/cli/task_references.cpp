#include "gptpolicy/cli/task_references.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <ostream>

#include "gptpolicy/agent/demo_recording.hpp"
#include "gptpolicy/cli/recorded_demo.hpp"
#include "gptpolicy/cli/reference_inputs_digest.hpp"
#include "gptpolicy/context/keyframe_cache.hpp"
#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/record/video_encoder.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"

namespace gptpolicy::cli {
namespace {

namespace fs = std::filesystem;
using agent::ConfigError;
using nlohmann::json;

constexpr const char* kTempPrefix = ".tmp-";

// Removes the directory when the generation does not reach its rename.
class TempDir {
 public:
  explicit TempDir(fs::path p) : path_(std::move(p)) {}
  ~TempDir() {
    std::error_code ec;
    if (!path_.empty()) fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  void release() { path_.clear(); }

 private:
  fs::path path_;
};

// Temporary directories of generations whose process is gone (killed before its clean-up).
void remove_stale_temporaries(const fs::path& cache) {
  std::error_code ec;
  for (fs::directory_iterator it(cache, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(kTempPrefix, 0) != 0) continue;
    const auto dash = name.rfind('-');
    const long pid = std::strtol(name.c_str() + dash + 1, nullptr, 10);
    if (pid > 0 && pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) {
      std::error_code rm;
      fs::remove_all(it->path(), rm);
    }
  }
}

}  // namespace

json ReferenceSpec::to_json() const {
  if (source == "human")  // a human demonstration has one view and no decisions
    return {{"source", source}, {"seed", seed}, {"keyframes", keyframes}, {"fps", fps}};
  return {{"seed", seed},
          {"cameras", cameras},
          {"keyframes", keyframes},
          {"fps", fps},
          {"max_decisions", max_decisions}};
}

bool is_recorded_condition(const std::string& condition) {
  return condition == "robot_video" || condition == "robot_video_action" ||
         condition == "human_video";
}

ReferenceSpec reference_spec(const sim::Task& task, const std::string& condition) {
  const std::string where = "task " + task.id() + ": references." + condition;
  if (!is_recorded_condition(condition))
    throw ConfigError("--context",
                      "task references are made for human_video, robot_video and "
                      "robot_video_action, not " +
                          condition);
  if (!task.supports(condition))
    throw ConfigError("--context", "task " + task.id() + " does not list " + condition +
                                       " among its conditions; give a reference with --demo or "
                                       "--input");
  const json& refs = task.info().references;
  const auto it = refs.find(condition);
  if (it == refs.end())
    throw ConfigError("--context", where + ": is missing; give a reference with --demo or --input");
  const json& e = *it;
  if (!e.is_object()) throw ConfigError("--context", where + ": is not an object");
  ReferenceSpec s;
  const auto integer = [&](const char* key, long lo, long hi, long fallback) {
    const auto f = e.find(key);
    if (f == e.end() || f->is_null()) return fallback;
    if (!f->is_number_integer() || f->get<long long>() < lo || f->get<long long>() > hi)
      throw ConfigError("--context", where + "." + key + ": must be an integer in [" +
                                         std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<long>(f->get<long long>());
  };
  if (condition == "human_video") {
    s.source = "human";
    s.fps = 15.0;
    for (const char* key : {"cameras", "max_decisions"})
      if (e.contains(key))
        throw ConfigError("--context", where + "." + key +
                                           ": a human demonstration has one view and no "
                                           "decisions; give seed, keyframes and fps");
  }
  s.seed = static_cast<unsigned>(integer("seed", 0, 0xffffffffL, s.seed));
  s.keyframes = static_cast<int>(integer("keyframes", 0, 24, 0));
  s.max_decisions = static_cast<int>(integer("max_decisions", 1, 10000, s.max_decisions));
  if (const auto f = e.find("fps"); f != e.end() && !f->is_null()) {
    if (!f->is_number() || !std::isfinite(f->get<double>()) || f->get<double>() <= 0 ||
        f->get<double>() > 60)
      throw ConfigError("--context", where + ".fps: must be a number in (0, 60]");
    s.fps = f->get<double>();
  }
  if (const auto f = e.find("cameras"); f != e.end() && !f->is_null()) {
    if (!f->is_array()) throw ConfigError("--context", where + ".cameras: is not an array");
    for (std::size_t i = 0; i < f->size(); ++i) {
      const json& c = (*f)[i];
      if (!c.is_string())
        throw ConfigError("--context",
                          where + ".cameras[" + std::to_string(i) + "]: is not a string");
      s.cameras.push_back(c.get<std::string>());
    }
  }
  return s;
}

sim::HumanVideoEncoder human_video_encoder() {
  return [](const std::vector<fs::path>& jpegs, double fps, const fs::path& out) -> std::string {
    const auto video = record::encode_video(jpegs, fps, out);
    return video.ok ? std::string() : video.error;
  };
}

fs::path task_reference_cache_dir() {
  if (const char* d = std::getenv("GPTPOLICY_CACHE_DIR"); d && *d)
    return fs::path(d) / "task_references";
  if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
    return fs::path(xdg) / "gptpolicy" / "task_references";
  if (const char* home = std::getenv("HOME"); home && *home)
    return fs::path(home) / ".cache" / "gptpolicy" / "task_references";
  return {};
}

std::string task_reference_key(const sim::Task& task, const robot::RobotProfile& profile,
                               const ReferenceSpec& spec) {
  const fs::path file = asset_dir() / "tasks" / (task.id() + ".json");
  const json identity = {{"version", kTaskReferenceVersion},
                         {"code_sha256", kReferenceInputsDigest},
                         {"task", task.id()},
                         {"task_file_sha256", context::file_content_hash(file)},
                         {"robot", profile.name},
                         {"robot_profile_sha256", context::content_hash(profile.resolved.dump())},
                         {"spec", spec.to_json()}};
  return task.id() + "-" + profile.name + "-" + context::KeyframeCache::key(identity).substr(0, 16);
}

fs::path TaskReference::for_condition(const std::string& condition) const {
  return condition == "robot_video_action" ? video_action() : video();
}

namespace {

// The entry appears whole or not at all; an older one (refresh) goes first.
bool install_entry(TempDir& tmp, const fs::path& cache, const std::string& key,
                   const fs::path& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    const fs::path old = cache / (kTempPrefix + key + "-old-" + std::to_string(::getpid()));
    fs::rename(dir, old, ec);
    fs::remove_all(old, ec);
  }
  fs::rename(tmp.path(), dir, ec);
  if (ec) {
    // Another process may have made the same entry meanwhile: it is the same content.
    if (fs::is_regular_file(dir / "reference.json")) return false;
    throw std::runtime_error("cannot rename " + tmp.path().string() + " to " + dir.string() + ": " +
                             ec.message());
  }
  tmp.release();
  return true;
}

// A human_video entry: the task's human demonstration rendered into DIR/human and prepared as
// a human video (one view, heuristic keyframes at spec.keyframes) into DIR/video.
TaskReference make_human_reference(const sim::Task& task, const robot::RobotProfile& profile,
                                   const ReferenceSpec& spec, const fs::path& cache,
                                   const std::string& key, TaskReference ref,
                                   std::ostream& progress) {
  if (!task.has_human_demo())
    throw ConfigError("--context", "task " + task.id() +
                                       " lists a human_video reference but has no scripted "
                                       "human demonstration");
  std::error_code ec;
  const fs::path tmp_path = cache / (kTempPrefix + key + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp_path, ec);
  fs::create_directories(cache, ec);
  if (ec) throw std::runtime_error("cannot create " + cache.string() + ": " + ec.message());
  remove_stale_temporaries(cache);
  fs::create_directories(tmp_path, ec);
  if (ec) throw std::runtime_error("cannot create " + tmp_path.string() + ": " + ec.message());
  TempDir tmp(tmp_path);
  progress << "task reference: rendering the human demonstration of " << task.id() << " seed "
           << spec.seed << " on " << profile.name << " into " << ref.dir.string() << "\n";
  const interrupt::SigintScope sigint;  // Ctrl+C stops between frames and removes the temporary
  sim::HumanDemoOptions o;
  o.encode_video = human_video_encoder();
  o.seed = spec.seed;
  o.fps = spec.fps;
  o.progress = &progress;
  sim::HumanDemoResult human;
  try {
    human = sim::render_human_demo(task, profile, o, tmp.path() / "human");
  } catch (const std::invalid_argument& e) {
    throw ConfigError("--context", "task " + task.id() + " reference: " + e.what());
  }
  if (interrupt::requested()) throw std::runtime_error("task reference: interrupted");
  for (const auto& w : human.warnings) progress << "task reference: warning: " << w << "\n";
  context::DemoPreparationOptions p;
  p.views = {{sim::kHumanViewCamera, human.video}};
  p.mode = context::DemoMode::video;
  p.source = "human";
  p.instruction = task.instruction_for("human_video");
  p.title = task.id() + " human demonstration (seed " + std::to_string(spec.seed) + ")";
  p.stages = context::load_stage_notes(tmp.path() / "human" / "stages.json");
  if (spec.keyframes > 0) {
    // The paper's human references have 6-8 keyframes: the count is a target and a cap.
    p.selection.heuristic_target = spec.keyframes;
    p.selection.max_keyframes = spec.keyframes;
  }
  p.out = tmp.path() / "video";
  p.progress = &progress;
  progress << "task reference: preparing video\n";
  json prepared;
  try {
    const auto r = context::prepare_demonstration(p);
    prepared = {{"video", {{"keyframes", r.demo.keyframes.size()}, {"warnings", r.warnings}}}};
  } catch (const context::DemoPreparationError& e) {
    throw std::runtime_error("task reference: video: " + std::string(context::to_string(e.code())) +
                             ": " + e.what());
  }
  if (interrupt::requested()) throw std::runtime_error("task reference: interrupted");
  agent::write_json_file(tmp.path() / "reference.json", {{"version", kTaskReferenceVersion},
                                                         {"code_sha256", kReferenceInputsDigest},
                                                         {"task", task.id()},
                                                         {"robot", profile.name},
                                                         {"spec", spec.to_json()},
                                                         {"source", "human"},
                                                         {"duration_s", human.duration_s},
                                                         {"grasped", human.grasped},
                                                         {"missed", human.missed},
                                                         {"prepared", prepared}});
  if (!install_entry(tmp, cache, key, ref.dir)) return ref;
  ref.generated = true;
  progress << "task reference: ready: " << ref.dir.string() << "\n";
  return ref;
}

}  // namespace

TaskReference ensure_task_reference(const sim::Task& task, const robot::RobotProfile& profile,
                                    const std::string& robot_option, const ReferenceSpec& spec,
                                    bool refresh, std::ostream& progress) {
  const fs::path cache = task_reference_cache_dir();
  if (cache.empty())
    throw ConfigError("--context",
                      "no cache directory for task references (set "
                      "GPTPOLICY_CACHE_DIR, XDG_CACHE_HOME or HOME)");
  std::string key;
  try {
    key = task_reference_key(task, profile, spec);
  } catch (const std::exception& e) {
    throw ConfigError("--task", e.what());
  }
  TaskReference ref;
  ref.dir = cache / key;
  std::error_code ec;
  const bool complete = fs::is_regular_file(ref.dir / "reference.json", ec);
  if (complete && !refresh) return ref;
  if (spec.source == "human")
    return make_human_reference(task, profile, spec, cache, key, std::move(ref), progress);

  agent::DemoRecordingConfig rc;
  rc.task = task.id();
  rc.seed = spec.seed;
  rc.robot = robot_option;
  rc.video_fps = spec.fps;
  rc.cameras = spec.cameras;
  rc.keyframes = spec.keyframes;
  rc.max_decisions = spec.max_decisions;
  const fs::path tmp_path = cache / (kTempPrefix + key + "-" + std::to_string(::getpid()));
  fs::remove_all(tmp_path, ec);
  rc.out = tmp_path / "recording";
  // Every value checked (names the task file's entry) before anything is written.
  agent::ValidatedConfig validated;
  try {
    validated = agent::validate_demo_recording(rc);
  } catch (const ConfigError& e) {
    throw ConfigError("--context", "task " + task.id() + " reference: " + e.what());
  }
  fs::create_directories(cache, ec);
  if (ec) throw std::runtime_error("cannot create " + cache.string() + ": " + ec.message());
  remove_stale_temporaries(cache);
  TempDir tmp(tmp_path);
  progress << "task reference: recording " << task.id() << " seed " << spec.seed << " on "
           << profile.name << " into " << ref.dir.string() << "\n";
  const interrupt::SigintScope sigint;  // Ctrl+C stops between stages and removes the temporary
  const auto stop_if_interrupted = [] {
    if (interrupt::requested()) throw std::runtime_error("task reference: interrupted");
  };
  const agent::DemoRecording rec = agent::record_demonstration(std::move(validated), rc);
  if (rec.result.model_outcome == agent::ModelOutcome::interrupted) stop_if_interrupted();
  stop_if_interrupted();
  if (rec.result.model_outcome == agent::ModelOutcome::fault)
    throw std::runtime_error("task reference: the scripted recording ended in a fault: " +
                             rec.result.message);
  progress << "task reference: " << rec.result.decisions << " decisions, "
           << rec.frame_times_s.size() << " frames per camera, outcome "
           << rec.status.value("outcome", "unlabeled") << "; encoding videos\n";
  if (rec.status.value("outcome", "") != "success")  // kept: still what the oracle shows
    progress << "task reference: warning: the scripted episode did not succeed (max_decisions "
             << spec.max_decisions << "); the reference shows it as it ended\n";
  json videos = json::array();
  for (const auto& v : record::encode_videos(rec.dir, spec.fps)) {
    if (!v.ok)
      throw std::runtime_error("task reference: a camera's video failed: " + v.to_json().dump());
    videos.push_back(v.to_json());
  }
  stop_if_interrupted();
  json prepared = json::object();
  for (const auto& [name, mode] : {std::pair{"video", context::DemoMode::video},
                                   std::pair{"video_action", context::DemoMode::video_action}}) {
    progress << "task reference: preparing " << name << "\n";
    try {
      const auto r = prepare_recording(rec, profile.name, mode, tmp.path() / name, &progress);
      prepared[name] = {{"keyframes", r.demo.keyframes.size()}, {"warnings", r.warnings}};
    } catch (const context::DemoPreparationError& e) {
      throw std::runtime_error("task reference: " + std::string(name) + ": " +
                               context::to_string(e.code()) + ": " + e.what());
    }
    stop_if_interrupted();
  }
  agent::write_json_file(rec.dir / "recording.json",
                         agent::recording_manifest(rec, videos, prepared["video_action"]));
  agent::write_json_file(tmp.path() / "reference.json",
                         {{"version", kTaskReferenceVersion},
                          {"code_sha256", kReferenceInputsDigest},
                          {"task", task.id()},
                          {"robot", profile.name},
                          {"spec", spec.to_json()},
                          {"outcome", rec.status.value("outcome", "unlabeled")},
                          {"decisions", rec.result.decisions},
                          {"prepared", prepared}});
  if (!install_entry(tmp, cache, key, ref.dir)) return ref;
  ref.generated = true;
  progress << "task reference: ready: " << ref.dir.string() << "\n";
  return ref;
}

agent::TaskDemonstrationSource task_demonstration_source(const std::string& robot_option,
                                                         std::ostream& progress) {
  return [robot_option, &progress](const sim::Task& task, const robot::RobotProfile& profile,
                                   const std::string& condition) {
    const ReferenceSpec spec = reference_spec(task, condition);
    const TaskReference ref =
        ensure_task_reference(task, profile, robot_option, spec, false, progress);
    return agent::TaskDemonstration{ref.for_condition(condition), ref.generated ? "new" : "cached"};
  };
}

}  // namespace gptpolicy::cli
