// Remove and Reinsert Plug: seeded reset, the check and its thresholds, the socket's physics
// (clearance, seating), and the scripted oracle through the real episode runner.
#include "gptpolicy/sim/tasks/remove_reinsert_plug.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

std::unique_ptr<Task> plug_task() { return make_task("remove_reinsert_plug"); }

const PlugTask& as_plug(const std::unique_ptr<Task>& t) {
  const auto* p = dynamic_cast<const PlugTask*>(t.get());
  if (!p) throw std::logic_error("not a plug task");
  return *p;
}

SimRobot physics_robot(const Task& task, const char* robot = "yam") {
  return SimRobot(robot::load_robot_profile(robot), task.objects_xml(), {.cameras = false});
}

// The plug in the strip frame placed at an offset (m) and turned (rad) from socket i.
void place_in_strip(SimRobot& robot, const PlugTask& task, int socket,
                    const Eigen::Vector3d& offset,
                    const Eigen::Quaterniond& turn = Eigen::Quaterniond::Identity()) {
  geometry::Pose rel;
  rel.position = task.geometry().socket_in_strip(socket) + offset;
  rel.orientation = turn;
  robot.set_body_pose(PlugTask::kPlug, task.strip_pose(robot) * rel);
}

// Lifts the plug out of its socket (the monitor marks it) and seats it again.
void pull_out_and_reseat(SimRobot& robot, const PlugTask& task, int socket) {
  place_in_strip(robot, task, socket, {0, 0, task.geometry().prong_length + 0.03});
  robot.step(2);
  task.seat_plug(robot, socket);
  robot.hold(0.4);
}

int start_socket(const SimRobot& robot) {
  return static_cast<int>(robot.task_marks().at("socket"));
}

TEST(RemoveReinsertPlug, IsListedWithItsConditionsAndThresholds) {
  const auto task = plug_task();
  EXPECT_EQ(task->info().kind, "plug");
  EXPECT_TRUE(task->supports("robot_video"));
  EXPECT_TRUE(task->supports("robot_video_action"));
  EXPECT_FALSE(task->supports("goal_image"));
  EXPECT_TRUE(task->has_oracle());
  EXPECT_NE(task->instruction_for("robot_video").find("demonstration"), std::string::npos);
  EXPECT_EQ(task->instruction().find("demonstration"), std::string::npos);
  const auto d = task->describe();
  EXPECT_EQ(d["thresholds"]["seated_depth_tolerance_m"], 0.002);
  EXPECT_EQ(d["references"]["robot_video"]["cameras"].size(), 3u);
  EXPECT_EQ(as_plug(task).thresholds().seated_depth, 0.002);
}

TEST(RemoveReinsertPlug, ABrokenSpecNamesTheField) {
  std::ifstream in(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/tasks/remove_reinsert_plug.json");
  const json good = json::parse(in);
  EXPECT_NO_THROW(make_task_from_spec(good));
  const auto message = [](const json& spec) {
    try {
      make_task_from_spec(spec);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto bad = good;
  bad["strip"]["hole_half_width_m"] = 0.001;  // narrower than a prong
  EXPECT_NE(message(bad).find("plug.prong_half_width_m"), std::string::npos) << message(bad);
  bad = good;
  bad["plug"]["housing_half_size"] = {0.01, "wide", 0.02};
  EXPECT_NE(message(bad).find("plug.housing_half_size"), std::string::npos) << message(bad);
  bad = good;
  bad["thresholds"].erase("seated_depth_tolerance_m");
  EXPECT_NE(message(bad).find("thresholds.seated_depth_tolerance_m\": is missing"),
            std::string::npos)
      << message(bad);
  bad = good;
  bad["strip"]["sockets"] = 2.5;
  EXPECT_NE(message(bad).find("strip.sockets"), std::string::npos) << message(bad);
  bad = good;
  bad["placement"]["yaw"] = {0.3, -0.3};
  EXPECT_NE(message(bad).find("placement.yaw"), std::string::npos) << message(bad);
  bad = good;
  bad["strip"]["base_thickness_m"] = 0.02;  // holes 10 mm deep for 18 mm prongs
  EXPECT_NE(message(bad).find("shallower"), std::string::npos) << message(bad);
}

TEST(RemoveReinsertPlug, SameSeedSameSceneWithThePlugSeated) {
  const auto task = plug_task();
  const auto& plug = as_plug(task);
  auto a = physics_robot(*task), b = physics_robot(*task);
  task->reset(a, 7);
  task->reset(b, 7);
  EXPECT_EQ(std::vector<double>(a.data()->qpos, a.data()->qpos + a.model()->nq),
            std::vector<double>(b.data()->qpos, b.data()->qpos + b.model()->nq));
  std::set<int> sockets;
  double moved = 0.0;
  for (std::uint32_t seed = 0; seed < 6; ++seed) {
    task->reset(b, seed);
    sockets.insert(start_socket(b));
    moved +=
        (a.body(PlugTask::kStrip).pose.position - b.body(PlugTask::kStrip).pose.position).norm();
    // Recomputed from the bodies: the plug rests on the top face over its start socket.
    const auto strip = b.body(PlugTask::kStrip).pose;
    const auto rel = strip.inverse() * b.body(PlugTask::kPlug).pose;
    const auto socket = plug.geometry().socket_in_strip(start_socket(b));
    EXPECT_NEAR(rel.position.z(), plug.geometry().strip_height, 1e-3) << seed;
    EXPECT_LT((rel.position.head<2>() - socket.head<2>()).norm(), 2e-3) << seed;
    EXPECT_NEAR(strip.position.z(), 0.0, 1e-3) << seed;  // on the table
  }
  EXPECT_GT(moved, 0.05);
  EXPECT_GE(sockets.size(), 2u);
}

TEST(RemoveReinsertPlug, FailsOnTheInitialSceneAndAfterNoop) {
  const auto task = plug_task();
  auto robot = physics_robot(*task);
  task->reset(robot, 3);
  auto c = task->check(robot);
  EXPECT_TRUE(c.has_criterion);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.progress, 0.0);
  EXPECT_TRUE(c.details["seated"].get<bool>());  // seated, but never pulled out
  EXPECT_FALSE(c.details["pulled_out"].get<bool>());
  robot.hold(1.0);  // what noop leaves
  c = task->check(robot);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.progress, 0.0);
}

TEST(RemoveReinsertPlug, NoopThroughTheRunnerFails) {
  const auto task = plug_task();
  auto robot = physics_robot(*task);
  task->reset(robot, 0);
  providers::NoopProvider noop;
  struct Quiet : agent::EpisodeObserver {
    void event(json) override {}
    void frame(int, const std::string&, const std::vector<std::uint8_t>&,
               agent::FrameSource) override {}
    void progress(const json&) override {}
    void usage(const json&) override {}
  } obs;
  agent::EpisodeRunner(robot, noop, obs, {.instruction = task->instruction()}).run();
  EXPECT_FALSE(task->check(robot).success);
}

TEST(RemoveReinsertPlug, PassesAfterAPullOutAndReseatAndFailsJustOutsideEachThreshold) {
  const auto task = plug_task();
  const auto& plug = as_plug(task);
  auto robot = physics_robot(*task);
  task->reset(robot, 5);
  const int s = start_socket(robot);
  pull_out_and_reseat(robot, plug, s);
  auto c = task->check(robot);
  ASSERT_TRUE(c.success) << c.details.dump(1);
  EXPECT_EQ(c.progress, 1.0);
  EXPECT_TRUE(c.details["pulled_out"].get<bool>());
  EXPECT_LT(c.details["strip_moved_m"].get<double>(), 1e-3);

  const auto& t = plug.thresholds();
  const auto ok_at = [&](const Eigen::Vector3d& offset, const Eigen::Quaterniond& turn) {
    place_in_strip(robot, plug, s, offset, turn);
    return task->check(robot).success;
  };
  const Eigen::Quaterniond none = Eigen::Quaterniond::Identity();
  // Depth: the housing above the top face.
  EXPECT_TRUE(ok_at({0, 0, t.seated_depth - 5e-4}, none));
  EXPECT_FALSE(ok_at({0, 0, t.seated_depth + 5e-4}, none));
  // Lateral: off the start socket's centre, along and across the strip.
  EXPECT_TRUE(ok_at({t.socket_lateral - 5e-4, 0, 0}, none));
  EXPECT_FALSE(ok_at({t.socket_lateral + 5e-4, 0, 0}, none));
  EXPECT_FALSE(ok_at({0, t.socket_lateral + 5e-4, 0}, none));
  // Yaw, modulo the half turn: a flipped plug is as good.
  const auto yaw = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()));
  };
  EXPECT_TRUE(ok_at({0, 0, 0}, yaw(t.yaw - 0.02)));
  EXPECT_FALSE(ok_at({0, 0, 0}, yaw(t.yaw + 0.02)));
  EXPECT_TRUE(ok_at({0, 0, 0}, yaw(M_PI - t.yaw + 0.02)));
  // Tilt.
  const auto roll = [](double a) {
    return Eigen::Quaterniond(Eigen::AngleAxisd(a, Eigen::Vector3d::UnitX()));
  };
  EXPECT_TRUE(ok_at({0, 0, 0}, roll(t.tilt - 0.02)));
  EXPECT_FALSE(ok_at({0, 0, 0}, roll(t.tilt + 0.02)));
  // Seated in another socket.
  plug.seat_plug(robot, (s + 1) % plug.geometry().sockets);
  c = task->check(robot);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.details["nearest_socket"], (s + 1) % plug.geometry().sockets);
  // Seated in its socket, but the pull-out mark is missing.
  plug.seat_plug(robot, s);
  EXPECT_TRUE(task->check(robot).success);
  robot.task_marks().erase("pulled_out");
  EXPECT_FALSE(task->check(robot).success);
}

TEST(RemoveReinsertPlug, MonitorMarksThePullOutOnlyWhenTheProngsClearTheHoles) {
  const auto task = plug_task();
  const auto& plug = as_plug(task);
  auto robot = physics_robot(*task);
  task->reset(robot, 2);
  const int s = start_socket(robot);
  const double clear = plug.geometry().prong_length + plug.thresholds().pulled_out_clearance;
  place_in_strip(robot, plug, s, {0, 0, clear - 1e-3});  // tips 1 mm short of the mark
  robot.step(1);
  EXPECT_FALSE(robot.task_marks().contains("pulled_out"));
  place_in_strip(robot, plug, s, {0.01, 0, clear + 1e-3});  // beside the socket: not aligned
  robot.step(1);
  EXPECT_TRUE(robot.task_marks().contains("pulled_out"));
  EXPECT_EQ(task->check(robot).progress, 0.5);
  // Held over the socket inside the clearance: aligned.
  place_in_strip(robot, plug, s, {0.001, 0, plug.geometry().prong_length + 0.004});
  robot.step(1);
  EXPECT_TRUE(robot.task_marks().contains("aligned"));
  EXPECT_EQ(task->check(robot).progress, 0.75);
}

// The plug pressed down with 4 N (more than a finger grip holds) from just above the socket,
// held upright and in place sideways as a stiff grasp holds it: only its height is free.
double pressed_depth(SimRobot& robot, const PlugTask& task, int socket,
                     const Eigen::Vector3d& offset) {
  place_in_strip(robot, task, socket,
                 offset + Eigen::Vector3d(0, 0, task.geometry().prong_length + 0.002));
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  const int b = mj_name2id(m, mjOBJ_BODY, PlugTask::kPlug);
  const int j = m->body_jntadr[b];
  double* q = d->qpos + m->jnt_qposadr[j];
  double* v = d->qvel + m->jnt_dofadr[j];
  const std::vector<double> held(q, q + 7);
  for (int i = 0; i < static_cast<int>(1.0 / robot.timestep()); ++i) {
    for (int k : {0, 1, 3, 4, 5, 6}) q[k] = held[static_cast<size_t>(k)];
    for (int k : {0, 1, 3, 4, 5}) v[k] = 0.0;
    d->xfrc_applied[6 * b + 2] = -4.0;
    robot.step(1);
  }
  d->xfrc_applied[6 * b + 2] = 0.0;
  return task.state(robot, socket).depth_above;
}

TEST(RemoveReinsertPlug, PlugEntersWithinTheClearanceAndJamsBeyondIt) {
  const auto task = plug_task();
  const auto& plug = as_plug(task);
  auto robot = physics_robot(*task);
  task->reset(robot, 1);
  const int s = start_socket(robot);
  const double clearance = plug.geometry().hole_half - plug.geometry().prong_half;
  ASSERT_NEAR(clearance, 0.002, 1e-9);
  // Inside the clearance: it goes in to full depth.
  for (const Eigen::Vector3d& off : {Eigen::Vector3d(0.0015, 0, 0), Eigen::Vector3d(0, -0.0015, 0)})
    EXPECT_LT(pressed_depth(robot, plug, s, off), plug.thresholds().seated_depth)
        << off.transpose();
  // 3 mm and more off: the prong tips stand on the strip's face.
  for (const Eigen::Vector3d& off :
       {Eigen::Vector3d(0.003, 0, 0), Eigen::Vector3d(0, 0.003, 0), Eigen::Vector3d(-0.005, 0, 0),
        Eigen::Vector3d(0, -0.005, 0), Eigen::Vector3d(0.004, 0.004, 0)})
    EXPECT_GT(pressed_depth(robot, plug, s, off), plug.geometry().prong_length - 0.003)
        << off.transpose();
}

TEST(RemoveReinsertPlug, ReleasedPlugStaysSeatedAndTheStripStaysPut) {
  const auto task = plug_task();
  const auto& plug = as_plug(task);
  auto robot = physics_robot(*task);
  task->reset(robot, 4);
  const int s = start_socket(robot);
  pull_out_and_reseat(robot, plug, s);
  const auto strip0 = robot.body(PlugTask::kStrip).pose.position;
  robot.hold(2.0);
  auto c = task->check(robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  EXPECT_LT(std::abs(c.details["depth_above_m"].get<double>()), 5e-4);
  // Pulled up with 3 N (about what a finger grip holds): the plug leaves, the strip stays.
  const int b = mj_name2id(robot.model(), mjOBJ_BODY, PlugTask::kPlug);
  for (int i = 0; i < 100; ++i) {
    robot.data()->xfrc_applied[6 * b + 2] = 3.0;
    robot.step(1);
  }
  robot.data()->xfrc_applied[6 * b + 2] = 0.0;
  EXPECT_LT((robot.body(PlugTask::kStrip).pose.position - strip0).norm(), 1e-3);
}

struct Recorder : agent::EpisodeObserver {
  std::vector<json> events;
  void event(json e) override { events.push_back(std::move(e)); }
  void frame(int, const std::string&, const std::vector<std::uint8_t>&,
             agent::FrameSource) override {}
  void progress(const json&) override {}
  void usage(const json&) override {}
};

struct ScriptedRun {
  agent::EpisodeResult result;
  TaskCheck before_release, final;
  std::vector<double> qpos;
  int decisions = 0;
};

ScriptedRun run_oracle(const Task& task, std::uint32_t seed, const char* robot_name = "yam") {
  SimRobot robot(robot::load_robot_profile(robot_name), task.objects_xml(),
                 {.image_width = 96, .image_height = 72});
  task.reset(robot, seed);
  const auto oracle = task.make_oracle(robot);
  ScriptedRun run;
  providers::ScriptedProvider p([&] {
    std::string reply = oracle->next_reply();
    // The moment before the gripper opens at the seat: pushed in, but still held.
    if (reply.find("release it") != std::string::npos && run.before_release.details.is_null())
      run.before_release = task.check(robot);
    return reply;
  });
  Recorder obs;
  run.result = agent::EpisodeRunner(robot, p, obs, {.instruction = task.instruction()}).run();
  run.final = task.check(robot);
  run.qpos.assign(robot.data()->qpos, robot.data()->qpos + robot.model()->nq);
  return run;
}

TEST(RemoveReinsertPlug, ScriptedOracleReinsertsThePlugAndTheSameSeedEndsTheSame) {
  const auto task = plug_task();
  const auto a = run_oracle(*task, 0);
  EXPECT_EQ(agent::to_string(a.result.model_outcome), "done") << a.result.message;
  EXPECT_TRUE(a.final.success) << a.final.details.dump(1);
  EXPECT_LT(a.result.decisions, 40);
  // Pushed in while held: seated, but not released, so not yet a success.
  ASSERT_FALSE(a.before_release.details.is_null());
  EXPECT_FALSE(a.before_release.success) << a.before_release.details.dump(1);
  EXPECT_FALSE(a.before_release.details["released"].get<bool>());
  EXPECT_TRUE(a.before_release.details["pulled_out"].get<bool>());
  EXPECT_LT(a.final.details["strip_moved_m"].get<double>(), 2e-3);
  const auto b = run_oracle(*task, 0);
  EXPECT_EQ(b.result.decisions, a.result.decisions);
  EXPECT_EQ(b.qpos, a.qpos);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
