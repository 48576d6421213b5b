#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "gptpolicy/cli/commands.hpp"
#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/motion/profile.hpp"
#include "gptpolicy/protocol/request.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace gptpolicy::cli {
namespace {

using nlohmann::json;

json read_json_file(const std::string& path, const char* what) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(std::string("cannot open ") + what + " " + path);
  json j = json::parse(in, nullptr, false);
  if (j.is_discarded()) throw std::runtime_error(std::string(what) + " " + path + " is not JSON");
  return j;
}

// One line of `motion profile`: {"duration", "samples": [[t, p, v, a], ...]} or {"error"}.
json profile_line(const json& in) {
  auto num = [&](const char* k) {
    if (!in.contains(k) || !in[k].is_number())
      throw std::invalid_argument(std::string("\"") + k + "\" must be a number");
    return in[k].get<double>();
  };
  auto p = motion::ProgressProfile::rest_to_rest(
      num("distance"), {num("max_velocity"), num("max_acceleration"), num("max_jerk")});
  if (!p) throw std::invalid_argument(p.error());
  std::vector<double> times;
  if (in.contains("sample_times")) {
    times = in["sample_times"].get<std::vector<double>>();
  } else {
    // Without sample times: the 7 phase boundaries.
    double t = 0.0;
    times.push_back(0.0);
    for (double d : p->phase_durations()) times.push_back(t += d);
  }
  json samples = json::array();
  for (double t : times) {
    const auto s = p->at(t);
    samples.push_back({t, s.position, s.velocity, s.acceleration});
  }
  return {{"duration", p->duration()}, {"samples", samples}};
}

Eigen::VectorXd parse_joints(const std::string& csv) {
  std::vector<double> v;
  std::stringstream ss(csv);
  std::string item;
  while (std::getline(ss, item, ',')) {
    size_t used = 0;
    v.push_back(std::stod(item, &used));
    if (used != item.size()) throw std::invalid_argument("bad joint value \"" + item + "\"");
  }
  return Eigen::Map<Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

json plan_json(const motion::Plan& plan, const robot::RobotProfile& profile, bool check) {
  json out = {{"accepted", plan.accepted}};
  if (check) out["executed"] = false;
  if (!plan.accepted) {
    const auto& r = *plan.rejection;
    out["reason"] = motion::to_string(r.reason);
    out["message"] = r.message;
    out["arm"] = r.arm;
    out["segment"] = r.segment;
    out["sample"] = r.sample;
    out["residual_m"] = r.residual_m;
    out["residual_rad"] = r.residual_rad;
    return out;
  }
  out["reason"] = nullptr;
  out["duration_s"] = plan.duration_s;
  out["start_delay_s"] = plan.start_delay_s;
  out["final_hold_s"] = plan.final_hold_s;
  out["segment_durations_s"] = plan.segment_durations_s;
  out["ik_tolerances"] = {{"m", profile.motion.ik.execution_tolerance_m},
                          {"rad", profile.motion.ik.execution_tolerance_rad}};
  json arms = json::object();
  for (const auto& a : plan.arms) {
    if (!a.moves) {
      arms[a.arm] = {{"moves", false}, {"samples", 0}};
      continue;
    }
    const auto& q = a.joints.back();
    json tcp = json::array();
    for (const auto& p : a.planned_tcp)
      tcp.push_back({p.position.x(), p.position.y(), p.position.z()});
    arms[a.arm] = {{"moves", true},
                   {"samples", a.ik_samples},
                   {"final_joints", std::vector<double>(q.data(), q.data() + q.size())},
                   {"endpoint_error_m", a.segment_error_m.back()},
                   {"endpoint_error_rad", a.segment_error_rad.back()},
                   {"segment_endpoint_error_m", a.segment_error_m},
                   {"segment_endpoint_error_rad", a.segment_error_rad},
                   {"planned_tcp_points", tcp},
                   {"time_scale", a.time_scale},
                   {"max_ratio_velocity", a.ratios.velocity},
                   {"max_ratio_acceleration", a.ratios.acceleration},
                   {"max_ratio_jerk", a.ratios.jerk}};
  }
  out["arms"] = arms;
  return out;
}

struct MotionOptions {
  std::string robot = "yam";
  std::string joints;
  std::string state;
  std::string request;
};

}  // namespace

void add_motion_commands(CLI::App& app) {
  auto* motion = app.add_subcommand("motion", "Kinematics and motion planning");
  motion->require_subcommand(1);
  auto opts = std::make_shared<MotionOptions>();

  motion
      ->add_subcommand("profile",
                       "Read JSON lines {distance, max_velocity, max_acceleration, max_jerk, "
                       "sample_times?}; write {duration, samples: [[t, p, v, a]]} per line")
      ->callback([] {
        std::string line;
        int failures = 0;
        while (std::getline(std::cin, line)) {
          if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
          try {
            const json in = json::parse(line);
            std::cout << profile_line(in).dump() << "\n";
          } catch (const std::exception& e) {
            ++failures;
            std::cout << json{{"error", e.what()}}.dump() << "\n";
          }
        }
        if (failures) throw CLI::RuntimeError(1);
      });

  auto* fk = motion->add_subcommand("fk", "TCP pose in the arm's base frame for joint angles");
  fk->add_option("--robot", opts->robot, "yam, arx_x5, or a profile .json")->capture_default_str();
  fk->add_option("--joints", opts->joints, "q1,...,q6 in radians")->required();
  fk->callback([opts] {
    const auto profile = robot::load_robot_profile(opts->robot);
    const Eigen::VectorXd q = parse_joints(opts->joints);
    if (q.size() != profile.model.dof())
      throw std::invalid_argument("--joints needs " + std::to_string(profile.model.dof()) +
                                  " values, got " + std::to_string(q.size()));
    const auto pose = profile.model.fk(q);
    std::cout << json{{"pose_xyzquat", geometry::to_xyzquat(pose)},
                      {"pose_xyzrpy", geometry::to_xyzrpy(pose)}}
                     .dump()
              << "\n";
  });

  auto* plan = motion->add_subcommand(
      "plan", "Plan a move_to / move_eef_chunk / check_path request from measured joints");
  plan->add_option("--robot", opts->robot, "yam, arx_x5, or a profile .json")
      ->capture_default_str();
  plan->add_option("--state", opts->state, "STATE.json: {\"left\": [joints], \"right\": [joints]}")
      ->required();
  plan->add_option("--request", opts->request, "REQUEST.json: one tool call")->required();
  plan->callback([opts] {
    const auto profile = robot::load_robot_profile(opts->robot);
    const json state = read_json_file(opts->state, "state");
    const json request = read_json_file(opts->request, "request");
    const auto& catalog = protocol::ToolCatalog::builtin(protocol::Embodiment::bimanual);
    auto call = protocol::normalize_reply(request.dump(), catalog);
    if (!call) {
      std::cout << json{{"accepted", false},
                        {"reason", protocol::to_string(call.error().reason)},
                        {"message", call.error().message}}
                       .dump()
                << "\n";
      throw CLI::RuntimeError(1);
    }
    std::vector<motion::Waypoint> waypoints;
    bool check = false;
    if (auto* m = std::get_if<protocol::MoveTo>(&call->request)) {
      waypoints.push_back(m->target);
    } else if (auto* c = std::get_if<protocol::MoveEefChunk>(&call->request)) {
      waypoints = c->poses;
    } else if (auto* p = std::get_if<protocol::CheckPath>(&call->request)) {
      waypoints = p->poses;
      check = true;
    } else {
      throw std::invalid_argument("request must be move_to, move_eef_chunk or check_path, got " +
                                  call->name);
    }
    const auto& names = protocol::arm_names(protocol::Embodiment::bimanual);
    std::vector<Eigen::VectorXd> measured;
    for (const auto& arm : names) {
      if (!state.contains(arm) || !state[arm].is_array())
        throw std::invalid_argument("state needs \"" + arm + "\": [joints]");
      const auto v = state[arm].get<std::vector<double>>();
      measured.push_back(
          Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size())));
    }
    motion::Planner planner(profile.model, profile.motion);
    motion::PlanScratch scratch;
    const auto result = planner.plan(waypoints, measured, names, scratch);
    std::cout << plan_json(result, profile, check).dump() << "\n";
  });
}

}  // namespace gptpolicy::cli
