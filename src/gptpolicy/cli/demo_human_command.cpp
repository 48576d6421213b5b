// `gptpolicy demo human`: a task's scripted human demonstration filmed from the third-person
// camera (sim/human_demonstrator.hpp; docs/human_demonstrations.md).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <memory>

#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/cli/task_references.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/human_demonstrator.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::cli {
namespace {

namespace fs = std::filesystem;

struct HumanFlags {
  std::string task, robot = "yam", out;
  long long seed = -1;
  double fps = 15.0;
};

[[noreturn]] void refuse(const std::string& flag, const std::string& message) {
  std::cerr << "gptpolicy demo human: " << flag << ": " << message << "\n";
  throw CLI::RuntimeError(2);
}

void render(const HumanFlags& f) {
  // Every flag is checked before DIR is created.
  if (f.seed < 0 || f.seed > 0xffffffffLL) refuse("--seed", "must be an integer in [0, 2^32)");
  if (!std::isfinite(f.fps) || f.fps <= 0 || f.fps > 60)
    refuse("--fps", "the video rate must be in (0, 60] frames per second");
  std::unique_ptr<sim::Task> task;
  try {
    task = sim::make_task(f.task);
  } catch (const std::exception& e) {
    refuse("--task", e.what());
  }
  if (!task->has_human_demo()) {
    std::string with;
    for (const auto& id : sim::task_ids()) try {
        if (sim::make_task(id)->has_human_demo()) with += (with.empty() ? "" : ", ") + id;
      } catch (const std::exception&) {
      }
    refuse("--task", "task " + task->id() +
                         " has no scripted human demonstration (tasks with one: " +
                         (with.empty() ? "none" : with) + ")");
  }
  robot::RobotProfile profile;
  try {
    profile = robot::load_robot_profile(f.robot);
  } catch (const std::exception& e) {
    refuse("--robot", e.what());
  }
  const fs::path out(f.out);
  std::error_code ec;
  if (f.out.empty()) refuse("--out", "is empty");
  if (fs::exists(out, ec) && (!fs::is_directory(out, ec) || !fs::is_empty(out, ec)))
    refuse("--out", out.string() + " exists and is not empty");

  sim::HumanDemoOptions o;
  o.encode_video = human_video_encoder();
  o.seed = static_cast<std::uint32_t>(f.seed);
  o.fps = f.fps;
  o.progress = &std::cerr;
  sim::HumanDemoResult r;
  {
    // Ctrl+C stops between frames; the temporary directory goes and DIR never appears.
    const interrupt::SigintScope sigint;
    try {
      r = sim::render_human_demo(*task, profile, o, out);
    } catch (const std::runtime_error& e) {
      std::cerr << "gptpolicy demo human: " << e.what() << "; nothing written\n";
      throw CLI::RuntimeError(interrupt::requested() ? 130 : 1);
    }
  }
  for (const auto& w : r.warnings) std::cerr << "gptpolicy demo human: warning: " << w << "\n";
  std::cout << "video: " << r.video.string() << "\n"
            << "duration: " << r.duration_s << " s, " << r.frames << " frames at " << f.fps
            << " fps\n"
            << "grasped: " << r.grasped.size() << ", missed: " << r.missed.size() << "\n"
            << "manifest: " << (out / "human.json").string() << "\n";
}

}  // namespace

void add_demo_human_command(CLI::App& demo) {
  auto f = std::make_shared<HumanFlags>();
  auto* c = demo.add_subcommand(
      "human",
      "Render a task's simulated human demonstration (human.mp4, human.json, stages.json)");
  c->add_option("--task", f->task, "Task id (gptpolicy tasks)")->required();
  c->add_option("--seed", f->seed, "Seed of the scene")->required();
  c->add_option("--out", f->out, "Output directory (must not exist, or be empty)")->required();
  c->add_option("--robot", f->robot, "yam, arx_x5, or a profile .json (at home, never moves)")
      ->capture_default_str();
  c->add_option("--fps", f->fps, "Video frames per simulated second")->capture_default_str();
  c->callback([f] { render(*f); });
}

}  // namespace gptpolicy::cli
