#include <filesystem>
#include <fstream>
#include <iostream>

#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/sim/sim_robot.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::cli {
namespace {

struct RenderOptions {
  std::string task = "tabletop";
  unsigned seed = 0;
  std::string out;
  std::string robot = "yam";
  int width = 640, height = 480;
};

}  // namespace

void add_sim_commands(CLI::App& app) {
  auto* sim = app.add_subcommand("sim", "The MuJoCo simulator");
  sim->require_subcommand(1);
  auto opts = std::make_shared<RenderOptions>();
  auto* render = sim->add_subcommand(
      "render", "Reset a task with a seed and write top.png, left_wrist.png, right_wrist.png");
  render->add_option("--task", opts->task, "Task id (gptpolicy tasks)")->capture_default_str();
  render->add_option("--seed", opts->seed, "Seed of the initial state")->capture_default_str();
  render->add_option("--out", opts->out, "Directory for the images")->required();
  render->add_option("--robot", opts->robot, "yam, arx_x5, or a profile .json")
      ->capture_default_str();
  render->add_option("--width", opts->width, "Image width")->capture_default_str();
  render->add_option("--height", opts->height, "Image height")->capture_default_str();
  render->callback([opts] {
    const auto task = sim::make_task(opts->task);
    sim::SimOptions so;
    so.image_width = opts->width;
    so.image_height = opts->height;
    sim::SimRobot robot(robot::load_robot_profile(opts->robot), task->objects_xml(), so);
    task->reset(robot, opts->seed);
    std::filesystem::create_directories(opts->out);
    nlohmann::json cameras = nlohmann::json::object();
    for (const auto& f : robot.capture()) {
      const auto path = std::filesystem::path(opts->out) / (f.camera + ".png");
      perception::write_png(f.image, path);
      cameras[f.camera] = f.model.to_json();
      std::cout << path.string() << "\n";
    }
    std::ofstream(std::filesystem::path(opts->out) / "cameras.json") << cameras.dump(2) << "\n";
  });
}

}  // namespace gptpolicy::cli
