// `gptpolicy hardware serve`: real arms behind the robot bridge (docs/hardware.md). Every option
// is checked, and the profile's calibration read, before a driver starts or the port is bound.
#include <csignal>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "gptpolicy/agent/episode_safety.hpp"
#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/interrupt.hpp"
#include "gptpolicy/robot/bridge/server.hpp"
#include "gptpolicy/robot/hardware/arx5_driver.hpp"
#include "gptpolicy/robot/hardware/ffmpeg_camera.hpp"
#include "gptpolicy/robot/hardware/hardware_robot.hpp"
#include "gptpolicy/robot/hardware/pipe_arm_driver.hpp"

namespace gptpolicy::cli {
namespace {

namespace hw = robot::hardware;

struct HardwareOptions {
  std::string robot = "yam";
  std::vector<std::string> arms, cameras;
  std::string listen = "127.0.0.1:8765";
  std::string token_file;
  double watchdog_s = 1.0;
};

//! "NAME=VALUE" by name; throws naming the option.
std::map<std::string, std::string> by_name(const std::vector<std::string>& items, const std::string& option) {
  std::map<std::string, std::string> out;
  for (const auto& s : items) {
    const auto eq = s.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
      throw CLI::ValidationError(option, "\"" + s + "\" is not NAME=SPEC");
    if (!out.emplace(s.substr(0, eq), s.substr(eq + 1)).second)
      throw CLI::ValidationError(option, s.substr(0, eq) + " is given twice");
  }
  return out;
}

std::vector<std::string> split_commas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  for (std::string part; std::getline(in, part, ',');) out.push_back(part);
  return out;
}

void serve_hardware(const HardwareOptions& o) {
  namespace bridge = robot::bridge;
  robot::RobotProfile profile;
  try {
    profile = robot::load_robot_profile(o.robot);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--robot", e.what());
  }
  const auto arms = by_name(o.arms, "--arm");
  const auto cams = by_name(o.cameras, "--camera");
  for (const auto& a : profile.arms) {
    const auto it = arms.find(a.name);
    if (it == arms.end()) throw CLI::ValidationError("--arm", "arm " + a.name + " of " + profile.name + " has no driver");
    const bool pipe = it->second.rfind("pipe:", 0) == 0 && it->second.size() > 5;
    const bool arx5 = it->second.rfind("arx5:", 0) == 0 && it->second.size() > 5;
    if (!pipe && !arx5) throw CLI::ValidationError("--arm", it->second + ": use pipe:CMD,ARG,... or arx5:CAN");
    if (arx5 && !hw::have_arx5_driver())
      throw CLI::ValidationError("--arm", "this build has no ARX X5 driver (configure with -DGPTPOLICY_ARX5_SDK=ON)");
  }
  for (const auto& [name, spec] : arms)
    if (std::none_of(profile.arms.begin(), profile.arms.end(), [&](const auto& a) { return a.name == name; }))
      throw CLI::ValidationError("--arm", profile.name + " has no arm " + name);
  for (const auto& c : profile.cameras)
    if (!cams.count(c)) throw CLI::ValidationError("--camera", "camera " + c + " of " + profile.name + " has no source");
  if (!profile.camera_calibration)
    throw CLI::ValidationError("--robot", "profile " + profile.name +
                                              " has no camera_calibration: a real robot's cameras need one "
                                              "(docs/hardware.md)");
  bridge::ServerOptions so;
  try {
    so.listen = bridge::parse_listen_address(o.listen);
    if (!o.token_file.empty()) so.token = bridge::read_token_file(o.token_file);
  } catch (const std::exception& e) {
    throw CLI::ValidationError("--listen", e.what());
  }
  so.token_source = o.token_file;
  so.watchdog_s = o.watchdog_s;
  so.heartbeat_s = std::min(0.5, o.watchdog_s / 4.0);
  so.name = "gptpolicy hardware " + profile.name;
  so.interventions = !agent::safety_disabled_by_environment();
  try {
    bridge::validate(so);
  } catch (const std::invalid_argument& e) {
    throw CLI::ValidationError("serve", e.what());
  }
  // Now the drivers start: each sidecar answers its first reading, each camera its first frame.
  std::vector<std::unique_ptr<hw::ArmDriver>> drivers;
  for (const auto& a : profile.arms) {
    const std::string& spec = arms.at(a.name);
    if (spec.rfind("pipe:", 0) == 0)
      drivers.push_back(std::make_unique<hw::PipeArmDriver>(split_commas(spec.substr(5)), profile.model.dof()));
    else
      drivers.push_back(hw::make_arx5_driver("X5", spec.substr(5), profile.gripper_opening_m));
  }
  std::vector<std::unique_ptr<hw::CameraSource>> sources;
  for (const auto& c : profile.cameras)
    sources.push_back(std::make_unique<hw::FfmpegCamera>(cams.at(c), profile.image_width, profile.image_height));
  hw::HardwareRobot robot(profile, std::move(drivers), std::move(sources));
  ::signal(SIGPIPE, SIG_IGN);  // a peer or a sidecar that went away is an error, not the end
  bridge::Server server(robot, so);
  interrupt::SigintScope sigint;
  std::cout << server.url() << std::endl;
  server.serve();
  robot.stop();
}

}  // namespace

void add_hardware_command(CLI::App& app) {
  auto* hardware = app.add_subcommand("hardware", "Real arms behind the robot bridge (docs/hardware.md)");
  hardware->require_subcommand(1);
  auto o = std::make_shared<HardwareOptions>();
  auto* serve = hardware->add_subcommand("serve", "Serve real arms and cameras for `run --robot-url`");
  serve->add_option("--robot", o->robot,
                    "The calibrated profile .json (extends yam or arx_x5: base poses, tcp_offset_xyzquat, "
                    "camera_calibration)")
      ->capture_default_str();
  serve->add_option("--arm", o->arms,
                    "NAME=pipe:CMD,ARG,... (a sidecar such as scripts/hardware/i2rt_arm.py) or NAME=arx5:CAN")
      ->required();
  serve->add_option("--camera", o->cameras, "NAME=/dev/videoN (any FFmpeg input) for each profile camera");
  serve->add_option("--listen", o->listen, "HOST:PORT; off loopback needs --token-file")->capture_default_str();
  serve->add_option("--token-file", o->token_file, "File (mode 0600) with the shared token");
  serve->add_option("--watchdog", o->watchdog_s,
                    "Seconds without a message from the policy side before the arms stop and hold")
      ->capture_default_str();
  serve->callback([o] { serve_hardware(*o); });
}

}  // namespace gptpolicy::cli
