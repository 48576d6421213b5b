#include <filesystem>
#include <fstream>
#include <iostream>

#include "gptpolicy/agent/episode_safety.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/robot/bridge/server.hpp"
#include "gptpolicy/sim/served_scene.hpp"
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

struct ServeOptions {
  std::string task = "arrange_t_shape";
  unsigned seed = 0;
  std::string robot = "yam";
  std::string listen = "127.0.0.1:8765";
  std::string token_file;
  double watchdog_s = 2.0, heartbeat_s = 0.5;
  int sessions = 0;
};

// `sim serve`: the simulator behind the robot bridge. Everything is checked before it binds.
void serve_simulator(const ServeOptions& o) {
  namespace bridge = robot::bridge;
  bridge::ServerOptions so;
  try {
    so.listen = bridge::parse_listen_address(o.listen);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--listen", e.what());
  }
  if (!o.token_file.empty()) {
    try {
      so.token = bridge::read_token_file(o.token_file);
    } catch (const std::exception& e) {
      throw CLI::ValidationError("--token-file", e.what());
    }
    so.token_source = o.token_file;
  }
  so.watchdog_s = o.watchdog_s;
  so.heartbeat_s = o.heartbeat_s;
  so.max_sessions = o.sessions;
  so.name = "gptpolicy sim serve";
  so.interventions = !agent::safety_disabled_by_environment();
  try {
    bridge::validate(so);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError("serve", e.what());
  }
  std::unique_ptr<sim::Task> task;
  try {
    task = sim::make_task(o.task);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--task", e.what());
  }
  robot::RobotProfile profile;
  try {
    profile = robot::load_robot_profile(o.robot);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--robot", e.what());
  }
  if (task->info().scene != profile.scene)
    throw CLI::ValidationError("--robot", "task " + task->id() + " is set in the " +
                                              task->info().scene + " scene and robot " +
                                              profile.name + " in the " + profile.scene);
  if (!so.interventions)
    std::cerr << "WARNING: " << agent::kDisableSafetyEnv
              << "=1: the server's run-time monitor does not stop motions (tests only)\n";
  sim::SimRobot robot(profile, task->objects_xml());
  // The monitor is the server's: set before the scene's reset, as in an in-process episode.
  bridge::Server server(robot, so);
  sim::ServedScene scene(*task, robot, o.seed);
  server.set_scene(&scene);
  interrupt::SigintScope sigint;
  std::cout << server.url() << std::endl;  // the first line: where to point --robot-url
  server.serve();
}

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

  auto so = std::make_shared<ServeOptions>();
  auto* serve = sim->add_subcommand(
      "serve",
      "Serve a simulated task over the robot bridge (docs/bridge.md) for `run --robot-url`");
  serve->add_option("--task", so->task, "Task id (gptpolicy tasks)")->capture_default_str();
  serve->add_option("--seed", so->seed, "Seed of the initial state (a client may reset to another)")
      ->capture_default_str();
  serve->add_option("--robot", so->robot, "yam, arx_x5, kino, or a profile .json")
      ->capture_default_str();
  serve->add_option("--listen", so->listen,
                    "HOST:PORT to listen on (port 0: any free one); off loopback needs --token-file")
      ->capture_default_str();
  serve->add_option("--token-file", so->token_file,
                    "File (mode 0600) with the shared token every client must present");
  serve->add_option("--watchdog", so->watchdog_s,
                    "Seconds without a message from the policy side before the robot stops and holds")
      ->capture_default_str();
  serve->add_option("--heartbeat", so->heartbeat_s, "Seconds between the server's heartbeats")
      ->capture_default_str();
  serve->add_option("--sessions", so->sessions,
                    "Exit after this many client sessions (0: until Ctrl+C)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  serve->callback([so] { serve_simulator(*so); });
}

}  // namespace gptpolicy::cli
