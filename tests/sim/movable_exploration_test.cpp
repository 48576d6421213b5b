#include "gptpolicy/sim/tasks/movable_exploration.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <iostream>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/kinematics/ik.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct Scene {
  std::unique_ptr<Task> task = make_task("movable_exploration");
  SimRobot robot;
  explicit Scene(std::uint32_t seed, bool cameras = false, int w = 160, int h = 90)
      : robot(robot::load_robot_profile("kino"), task->objects_xml(),
              {.image_width = w, .image_height = h, .cameras = cameras}) {
    task->reset(robot, seed);
  }
};

struct PrintObserver : agent::EpisodeObserver {
  bool print = false;
  void event(json e) override {
    if (print && e.value("type", "") == "tool_result") {
      const json& r = e["result"];
      std::cerr << "RESULT " << r.value("tool", "?") << " " << r.value("status", "?") << " "
                << r.value("message", "") << " sim " << e.value("sim_time_s", 0.0) << "\n";
      if (r.contains("execution_feedback")) std::cerr << "   " << r["execution_feedback"].dump().substr(0, 600) << "\n";
    }
  }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&,
             agent::FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

agent::EpisodeResult run_oracle(Scene& s, bool print = false) {
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] { return oracle->next_reply(); });
  PrintObserver obs;
  obs.print = print;
  return agent::EpisodeRunner(s.robot, p, obs,
                              {.instruction = s.task->instruction(), .max_decisions = 60})
      .run();
}

TEST(MovableExploration, DebugOracle) {
  if (!std::getenv("KINO_DEBUG")) GTEST_SKIP();
  Scene s(static_cast<std::uint32_t>(std::atoi(std::getenv("KINO_DEBUG"))));
  const auto r = run_oracle(s, true);
  const auto c = s.task->check(s.robot);
  std::cerr << "outcome " << static_cast<int>(r.model_outcome) << " " << r.message << " " << c.details.dump() << "\n";
  const mjModel* m = s.robot.model();
  for (int i = 0; i < s.robot.data()->ncon; ++i) {
    const auto& k = s.robot.data()->contact[i];
    const char* a = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[k.geom1]);
    const char* b = mj_id2name(m, mjOBJ_BODY, m->geom_bodyid[k.geom2]);
    std::cerr << "contact " << (a ? a : "world") << " - " << (b ? b : "world") << " " << k.dist << "\n";
  }
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
namespace gptpolicy::sim::tasks {
namespace {
TEST(MovableExploration, DebugIk) {
  if (!std::getenv("KINO_IK")) GTEST_SKIP();
  const auto p = robot::load_robot_profile("kino");
  kinematics::IkScratch scratch;
  Eigen::VectorXd q = p.home_joints;
  const auto start = p.model.fk(q);
  geometry::Pose target;
  const double x = std::atof(std::getenv("KINO_IK")), z = std::getenv("KINO_Z") ? std::atof(std::getenv("KINO_Z")) : 0.0;
  const double pitch = std::getenv("KINO_P") ? std::atof(std::getenv("KINO_P")) : M_PI / 2;
  target.position = {x, 0.0, z};
  // tool z pitched down by `pitch` from the base x axis, jaw along base y.
  target.orientation = Eigen::AngleAxisd(M_PI / 2 + pitch, Eigen::Vector3d::UnitY()) *
                       Eigen::Quaterniond::Identity();
  for (int k = 1; k <= 100; ++k) {
    geometry::Pose t = geometry::interpolate(start, target, k / 100.0);
    const auto r = kinematics::solve_ik(p.model, t, q, p.motion.ik, scratch);
    if (!r.accepted || k % 20 == 0) {
      std::cerr << k << " acc " << r.accepted << " err " << r.error_m << " " << r.error_rad
                << " q " << r.q.transpose() << " fail " << kinematics::to_string(r.failure) << "\n";
      if (!r.accepted) break;
    }
    q = r.q;
  }
}
}  // namespace
}  // namespace gptpolicy::sim::tasks
