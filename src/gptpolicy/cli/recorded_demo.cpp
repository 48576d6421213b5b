#include "gptpolicy/cli/recorded_demo.hpp"

#include <algorithm>

namespace gptpolicy::cli {

context::DemoPreparationResult prepare_recording(const agent::DemoRecording& rec,
                                                 const std::string& robot_name,
                                                 context::DemoMode mode,
                                                 const std::filesystem::path& out,
                                                 std::ostream* progress) {
  context::DemoPreparationOptions o;
  std::vector<std::string> cameras = rec.cameras;
  std::stable_partition(cameras.begin(), cameras.end(),
                        [](const std::string& c) { return c == "top"; });
  for (const auto& c : cameras) o.views.push_back({c, rec.dir / "video" / (c + ".mp4")});
  o.actions = rec.dir / "actions.jsonl";
  o.mode = mode;
  o.source = "robot";
  o.instruction = rec.instruction;
  o.title = rec.config.task + " (seed " + std::to_string(rec.config.seed) + ")";
  o.source_robot = robot_name;
  for (const auto& s : rec.stages) o.stages.push_back({s.t_s, s.tool, s.note});
  o.alignment.log_time_at_video_start = rec.video_start_s;
  if (rec.config.keyframes > 0) {
    // The count is a target and a cap: events and scene changes cannot push it above.
    o.selection.heuristic_target = rec.config.keyframes;
    o.selection.max_keyframes = rec.config.keyframes;
  }
  o.out = out;
  o.progress = progress;
  return context::prepare_demonstration(o);
}

}  // namespace gptpolicy::cli
