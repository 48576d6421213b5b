// `gptpolicy demo record`: a scripted simulator episode recorded as a robot demonstration
// (per-camera MP4, action log, stage notes), then prepared into demo.json.
#include <csignal>
#include <iostream>
#include <memory>

#include "gptpolicy/agent/demo_recording.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/recorded_demo.hpp"
#include "gptpolicy/context/demo_preparation.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/record/video_encoder.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

// demo.json through the keyframe helper's preparation: the top view first, Video + Action.
json prepare_demo(const agent::DemoRecording& rec, const std::string& robot_name) {
  try {
    const auto r =
        prepare_recording(rec, robot_name, context::DemoMode::video_action, rec.dir, &std::cerr);
    return {
        {"file", "demo.json"}, {"keyframes", r.demo.keyframes.size()}, {"warnings", r.warnings}};
  } catch (const context::DemoPreparationError& e) {
    return {{"file", nullptr}, {"error", context::to_string(e.code())}, {"message", e.what()}};
  }
}

void record(const agent::DemoRecordingConfig& config) {
  // Every flag, the task, the robot and DIR are checked before DIR is created.
  agent::ValidatedConfig validated = agent::validate_demo_recording(config);
  const std::string robot_name = validated.profile.name;
  agent::DemoRecording rec;
  {
    const interrupt::SigintScope sigint;
    rec = agent::record_demonstration(std::move(validated), config);
  }

  json videos = json::array();
  bool videos_ok = !rec.cameras.empty();
  for (const auto& v : record::encode_videos(rec.dir, config.video_fps)) {
    videos.push_back(v.to_json());
    videos_ok = videos_ok && v.ok;
  }
  json demo;
  if (rec.result.model_outcome == agent::ModelOutcome::interrupted)
    demo = {
        {"file", nullptr}, {"error", "interrupted"}, {"message", "the recording was interrupted"}};
  else if (!videos_ok)
    demo = {{"file", nullptr}, {"error", "bad_video"}, {"message", "a camera's video failed"}};
  else
    demo = prepare_demo(rec, robot_name);
  agent::write_json_file(rec.dir / "recording.json", agent::recording_manifest(rec, videos, demo));

  std::cout << "recording: " << rec.dir.string() << "\n"
            << "outcome: " << rec.status.value("outcome", "unlabeled") << ", model outcome "
            << agent::to_string(rec.result.model_outcome) << ", " << rec.result.decisions
            << " decisions, " << rec.result.sim_time_s << " s simulated\n"
            << "video: " << rec.frame_times_s.size() << " frames per camera at " << config.video_fps
            << " fps, " << rec.cameras.size() << " cameras\n"
            << "actions: " << rec.action_rows << " rows at " << config.action_rate_hz << " Hz\n"
            << "stages: " << rec.stages.size() << " notes\n";
  if (demo["file"].is_string()) {
    std::cout << "demo: " << (rec.dir / "demo.json").string() << "\n";
  } else {
    std::cerr << "gptpolicy: demo.json not written: " << demo.value("message", "") << "\n";
    throw CLI::RuntimeError(1);
  }
}

}  // namespace

void add_demo_record_command(CLI::App& demo) {
  auto c = std::make_shared<agent::DemoRecordingConfig>();
  auto out = std::make_shared<std::string>();
  auto* rec = demo.add_subcommand(
      "record",
      "Record a task's scripted episode as a robot demonstration (video, actions, demo.json)");
  rec->add_option("--task", c->task, "Task id (gptpolicy tasks)")->required();
  rec->add_option("--seed", c->seed, "Seed of the initial state")->required();
  rec->add_option("--out", *out, "Recording directory (must not exist, or be empty)")->required();
  rec->add_option("--robot", c->robot, "yam, arx_x5, or a profile .json")->capture_default_str();
  rec->add_option("--fps", c->video_fps, "Video frames per simulated second")
      ->capture_default_str();
  rec->add_option("--action-rate", c->action_rate_hz, "Action-log rows per simulated second")
      ->capture_default_str();
  rec->add_option("--max-decisions", c->max_decisions, "Decision budget of the scripted episode")
      ->capture_default_str();
  rec->add_option("--cameras", c->cameras,
                  "Cameras recorded, comma-separated: top, left_wrist, right_wrist (default: all)")
      ->delimiter(',');
  rec->add_option("--keyframes", c->keyframes,
                  "Keyframes the heuristic selection aims at, at most (default: 14; at most "
                  "min(24, 48 / cameras))");
  rec->callback([c, out] {
    c->out = *out;
    record(*c);
  });
}

}  // namespace gptpolicy::cli
