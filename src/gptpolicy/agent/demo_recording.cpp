#include "gptpolicy/agent/demo_recording.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "gptpolicy/context/action_log.hpp"
#include "gptpolicy/context/keyframe_selection.hpp"
#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/perception/image.hpp"

namespace gptpolicy::agent {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// Half a physics step: a sample is due at the first step at or after its time.
constexpr double kDueSlack_s = 1e-9;

std::string frame_name(int k) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%06d.jpg", k);
  return buf;
}

bool write_file(const fs::path& file, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  return static_cast<bool>(out);
}

std::vector<double> to_vector(const Eigen::VectorXd& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

// Samples the simulator at physics-step resolution: an action-log row every 1 / rate and the
// cameras every 1 / fps of simulated time, counted from the start so nothing drifts.
class DemoSampler {
 public:
  DemoSampler(sim::SimRobot& robot, fs::path video_parts, double fps, double rate,
              std::vector<std::string> only)
      : robot_(robot),
        parts_(std::move(video_parts)),
        fps_(fps),
        rate_(rate),
        only_(std::move(only)) {}

  void start() {
    start_s_ = robot_.now();
    sample();
  }

  //! The observer hook: every physics step.
  void sample() {
    const double t = robot_.now();
    if (t + kDueSlack_s >= start_s_ + static_cast<double>(rows_due_) / rate_) {
      log_row(t);
      rows_due_ = static_cast<long>(std::floor((t - start_s_) * rate_ + kDueSlack_s)) + 1;
    }
    if (error_.empty() && t + kDueSlack_s >= start_s_ + static_cast<double>(frames_due_) / fps_) {
      capture(t);
      frames_due_ = static_cast<long>(std::floor((t - start_s_) * fps_ + kDueSlack_s)) + 1;
    }
  }

  context::ActionLog log;
  std::vector<double> frame_times_s;
  std::vector<std::string> cameras;
  const std::string& error() const { return error_; }

 private:
  sim::SimRobot& robot_;
  fs::path parts_;
  double fps_, rate_;
  std::vector<std::string> only_;  //!< cameras kept; empty: all
  double start_s_ = 0.0;
  long rows_due_ = 0, frames_due_ = 0;
  std::string error_;

  void log_row(double t) {
    // A fault recovery may rewind the clock: the log stays strictly increasing.
    if (!log.rows.empty() && t <= log.rows.back().t_s) return;
    context::ActionLogRow row;
    row.t_s = t;
    row.control_sample_index = static_cast<long>(log.rows.size());
    const auto& model = robot_.profile().model;
    const auto measured = robot_.measure();
    for (std::size_t i = 0; i < measured.size(); ++i) {
      const auto& m = measured[i];
      const Eigen::VectorXd target = robot_.joint_target(static_cast<int>(i));
      context::ArmRecord a;
      a.joint_measured_rad = to_vector(m.joint_pos);
      a.joint_target_rad = to_vector(target);
      a.eef_measured_xyz_xyzw = geometry::to_xyzquat(m.tcp);
      a.eef_target_xyz_xyzw = geometry::to_xyzquat(model.fk(target));
      a.gripper_command = m.gripper_command_normalized;
      a.gripper_measured = m.gripper_normalized;
      row.arms[m.arm] = std::move(a);
    }
    log.rows.push_back(std::move(row));
  }

  bool kept(const std::string& camera) const {
    return only_.empty() || std::find(only_.begin(), only_.end(), camera) != only_.end();
  }

  void capture(double t) {
    auto frames = robot_.capture();
    std::erase_if(frames, [this](const auto& f) { return !kept(f.camera); });
    if (frames.empty()) return;
    if (cameras.empty())
      for (const auto& f : frames) cameras.push_back(f.camera);
    const int k = static_cast<int>(frame_times_s.size());
    for (const auto& f : frames) {
      const fs::path dir = parts_ / f.camera;
      std::error_code ec;
      fs::create_directories(dir, ec);
      if (ec || !write_file(dir / frame_name(k), perception::encode_jpeg(f.image, 90))) {
        error_ = "cannot write " + (dir / frame_name(k)).string() +
                 (ec ? ": " + ec.message() : std::string());
        return;
      }
    }
    frame_times_s.push_back(t);
  }
};

// Keeps the scripted policy's notes with their simulated time, and draws a progress line.
class NoteObserver : public EpisodeObserver {
 public:
  explicit NoteObserver(sim::SimRobot& robot) : robot_(robot) {}
  void event(json e) override {
    if (!e.is_object() || e.value("type", "") != "decision") return;
    if (!e.contains("request") || !e["request"].is_object()) return;  // a refused reply
    const json& req = e["request"];
    StageAnnotation s;
    s.t_s = robot_.now();
    s.tool = req.contains("name") && req["name"].is_string() ? req["name"].get<std::string>() : "";
    if (req.contains("arguments") && req["arguments"].is_object() &&
        req["arguments"].contains("note") && req["arguments"]["note"].is_string())
      s.note = req["arguments"]["note"].get<std::string>();
    notes.push_back(std::move(s));
  }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&, FrameSource) override {}
  void progress(const json& s) override {
    std::cerr << "demo record: decision " << s.value("decisions", 0) << ", "
              << s.value("last_tool", "") << "\n";
  }
  void usage(const json&) override {}

  std::vector<StageAnnotation> notes;  //!< t_s in simulated time until record_demonstration

 private:
  sim::SimRobot& robot_;
};

}  // namespace

const std::vector<std::string>& simulator_cameras() {
  // The cameras sim::SimRobot renders (sim_robot.cpp), in its order.
  static const std::vector<std::string> names = {"top", "left_wrist", "right_wrist"};
  return names;
}

ValidatedConfig validate_demo_recording(const DemoRecordingConfig& c) {
  if (!(c.video_fps > 0.0) || c.video_fps > 60.0)
    throw ConfigError("--fps", "the video rate must be in (0, 60] frames per second");
  if (!(c.action_rate_hz > 0.0) || c.action_rate_hz > 500.0)
    throw ConfigError("--action-rate", "the action-log rate must be in (0, 500] Hz");
  if (c.max_decisions <= 0) throw ConfigError("--max-decisions", "must be positive");
  const auto& known = simulator_cameras();
  for (std::size_t i = 0; i < c.cameras.size(); ++i) {
    if (std::find(known.begin(), known.end(), c.cameras[i]) == known.end())
      throw ConfigError("--cameras",
                        "\"" + c.cameras[i] + "\" is not a camera (top, left_wrist, right_wrist)");
    if (std::find(c.cameras.begin(), c.cameras.begin() + static_cast<long>(i), c.cameras[i]) !=
        c.cameras.begin() + static_cast<long>(i))
      throw ConfigError("--cameras", "\"" + c.cameras[i] + "\" is named twice");
  }
  if (c.keyframes != 0) {
    const int views = static_cast<int>(c.cameras.empty() ? known.size() : c.cameras.size());
    const int limit = context::keyframe_limit(views);
    if (c.keyframes < 2 || c.keyframes > limit)
      throw ConfigError("--keyframes", "must be between 2 (first and last) and " +
                                           std::to_string(limit) + " for " + std::to_string(views) +
                                           " view(s) (at most 48 images), not " +
                                           std::to_string(c.keyframes));
  }
  if (c.out.empty()) throw ConfigError("--out", "a directory for the recording is required");
  if (c.task.empty()) throw ConfigError("--task", "a task id is required (gptpolicy tasks)");
  EpisodeConfig e;
  e.task = c.task;
  e.seed = c.seed;
  e.robot = c.robot;
  e.context = "none";
  e.policy = "scripted";
  e.max_decisions = c.max_decisions;
  e.out = c.out.string();
  e.video_fps = 0.0;  // the recording samples the cameras itself, at its own rate
  return validate(e);
}

DemoRecording record_demonstration(ValidatedConfig validated, const DemoRecordingConfig& config) {
  DemoRecording rec;
  rec.config = config;
  rec.dir = validated.run_dir;
  rec.instruction = validated.instruction;
  EpisodeSetup setup(std::move(validated), STDIN_FILENO, std::cerr);
  std::error_code ec;
  fs::create_directories(rec.dir / "video" / ".parts", ec);
  if (ec) throw std::runtime_error("cannot create " + rec.dir.string() + ": " + ec.message());

  // A recording samples the simulator at every physics step: never a remote robot.
  if (!setup.simulator()) throw std::logic_error("demo record needs the in-process simulator");
  sim::SimRobot& robot = *setup.simulator();
  DemoSampler sampler(robot, rec.dir / "video" / ".parts", config.video_fps,
                      config.action_rate_hz, config.cameras);
  NoteObserver observer(robot);
  sampler.start();
  robot.set_observer(robot.timestep(), [&sampler](sim::SimRobot&) { sampler.sample(); });
  EpisodeRunner runner(robot, setup.provider(), observer, setup.options());
  rec.result = runner.run();
  robot.set_observer(0.0, nullptr);
  rec.status = setup.final_status(rec.result, std::nullopt);
  if (!sampler.error().empty()) throw std::runtime_error(sampler.error());

  rec.cameras = sampler.cameras;
  rec.frame_times_s = sampler.frame_times_s;
  rec.video_start_s = rec.frame_times_s.empty() ? 0.0 : rec.frame_times_s.front();
  rec.action_rows = static_cast<int>(sampler.log.rows.size());
  for (auto s : observer.notes) {
    s.t_s -= rec.video_start_s;
    rec.stages.push_back(std::move(s));
  }
  sampler.log.file = rec.dir / "actions.jsonl";
  context::save_action_log(sampler.log, sampler.log.file);
  json stages = json::array();
  for (const auto& s : rec.stages)
    stages.push_back({{"t_s", s.t_s}, {"tool", s.tool}, {"note", s.note}});
  write_json_file(rec.dir / "stages.json", stages);
  return rec;
}

json recording_manifest(const DemoRecording& r, const json& videos, const json& demo) {
  return {{"schema_version", 1},
          {"kind", "robot_demonstration_recording"},
          {"task", r.config.task},
          {"seed", r.config.seed},
          {"robot", r.config.robot},
          {"instruction", r.instruction},
          {"fps", r.config.video_fps},
          {"action_rate_hz", r.config.action_rate_hz},
          {"cameras", r.cameras},
          {"keyframes_target", r.config.keyframes > 0 ? json(r.config.keyframes) : json(nullptr)},
          {"video_start_s", r.video_start_s},
          {"video_frames", r.frame_times_s.size()},
          {"frame_times_s", r.frame_times_s},
          {"action_log", "actions.jsonl"},
          {"action_rows", r.action_rows},
          {"stages", "stages.json"},
          {"outcome", r.status.value("outcome", "unlabeled")},
          {"outcome_source", r.status.value("outcome_source", "none")},
          {"model_outcome", to_string(r.result.model_outcome)},
          {"decisions", r.result.decisions},
          {"sim_time_s", r.result.sim_time_s},
          {"videos", videos},
          {"demo", demo}};
}

void write_json_file(const fs::path& file, const json& value) {
  const fs::path tmp = file.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    out << value.dump(2) << "\n";
    out.close();
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) throw std::runtime_error("cannot rename " + tmp.string() + ": " + ec.message());
}

}  // namespace gptpolicy::agent
