#include "gptpolicy/sim/tasks/lemon_to_pink_plate.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <optional>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct Scene {
  std::unique_ptr<Task> task = make_task("lemon_to_pink_plate");
  const HiddenPlateTask& plate = dynamic_cast<const HiddenPlateTask&>(*task);
  SimRobot robot;
  explicit Scene(std::uint32_t seed, bool cameras = false, const std::string& arm = "yam")
      : robot(robot::load_robot_profile(arm), task->objects_xml(),
              {.image_width = 160, .image_height = 120, .cameras = cameras}) {
    task->reset(robot, seed);
  }
  const HiddenPlateSpec& spec() const { return plate.spec(); }
  Eigen::Vector3d plate_at() const { return robot.body("plate").pose.position; }
  // The lemon put with its base at z, upright, at yaw 0; no stepping.
  void put_lemon(double x, double y, double z) {
    geometry::Pose p;
    p.position = {x, y, z};
    robot.set_body_pose("lemon", p);
  }
  // The towel laid flat far from plate and lemon, on the robot's side of the table.
  void towel_away() {
    std::mt19937 rng(1);
    geometry::Pose p;
    p.position = {0.0, 0.0, 0.0};
    p.position.x() = 0.62;
    place_cloth(robot, spec().towel, p, rng);
  }
};

using test::NullObserver;

// before_reply sees each oracle reply before it executes (the previous one has), to check the
// scene mid-episode without a second run.
agent::EpisodeResult run_oracle(Scene& s,
                                const std::function<void(const std::string&)>& before_reply = {},
                                int max_decisions = 80) {
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] {
    std::string reply = oracle->next_reply();
    if (before_reply) before_reply(reply);
    return reply;
  });
  NullObserver obs;
  return agent::EpisodeRunner(
             s.robot, p, obs,
             {.instruction = s.task->instruction(), .max_decisions = max_decisions})
      .run();
}

std::vector<double> qpos(SimRobot& r) { return {r.data()->qpos, r.data()->qpos + r.model()->nq}; }

// No scene: the task file alone (a reset costs about a second of simulated cloth).
TEST(LemonToPinkPlate, IsAHiddenPlateTaskWithSelfHistoryAndAnOracle) {
  const auto task = make_task("lemon_to_pink_plate");
  const auto& spec = dynamic_cast<const HiddenPlateTask&>(*task).spec();
  EXPECT_EQ(task->info().kind, "hidden_plate");
  EXPECT_EQ(task->title(), "Lemon To Pink Plate");
  EXPECT_TRUE(task->has_oracle());
  EXPECT_TRUE(task->supports("self_history"));
  EXPECT_NE(task->instruction_for("self_history"), task->instruction());
  // The documented thresholds are the ones the check uses.
  const auto& t = task->info().thresholds;
  EXPECT_DOUBLE_EQ(t["rest_height_tolerance_m"].get<double>(), spec.rest_height_tolerance_m);
  EXPECT_DOUBLE_EQ(t["edge_margin_m"].get<double>(), spec.edge_margin_m);
  EXPECT_DOUBLE_EQ(t["tilt_tolerance_rad"].get<double>(), spec.tilt_tolerance_rad);
  EXPECT_DOUBLE_EQ(t["open_min"].get<double>(), spec.open_min);
  EXPECT_DOUBLE_EQ(t["uncovered_max_share"].get<double>(), spec.uncovered_max_share);
  EXPECT_DOUBLE_EQ(t["cover_radius_m"].get<double>(), spec.cover_radius_m);
  EXPECT_DOUBLE_EQ(t["lifted_m"].get<double>(), spec.lifted_m);
}

TEST(LemonToPinkPlate, SameSeedSameSceneInTheDocumentedRegions) {
  Scene a(4), b(4), c(5);
  EXPECT_EQ(qpos(a.robot), qpos(b.robot));
  EXPECT_NE(qpos(a.robot), qpos(c.robot));
  for (Scene* s : {&a, &c}) {
    const auto p = s->plate_at();
    const auto l = s->robot.body("lemon").pose.position;
    EXPECT_GE(p.x(), s->spec().plate_x[0] - 0.005);
    EXPECT_LE(p.x(), s->spec().plate_x[1] + 0.005);
    EXPECT_GE(p.y(), s->spec().plate_y[0] - 0.005);
    EXPECT_LE(p.y(), s->spec().plate_y[1] + 0.005);
    EXPECT_GE(std::abs(l.y()), s->spec().lemon_abs_y[0] - 0.005);
    EXPECT_NEAR(l.z(), 0.0, 0.002);  // the lemon rests on the table, not on the towel
    EXPECT_NEAR(p.z(), 0.0, 0.002);
  }
}

// Every point of the plate's top (a 5 mm grid) has a towel node above it within 3/4 of the node
// spacing, computed here from the nodes' and the plate's simulated positions.
TEST(LemonToPinkPlate, TheTowelCoversThePlateAtReset) {
  for (std::uint32_t seed : {0u, 7u, 13u}) {
    Scene s(seed);
    const auto nodes = cloth_nodes(s.robot, s.spec().towel);
    const auto p = s.plate_at();
    const double top = p.z() + s.spec().plate_height_m;
    const double reach = 0.75 * s.spec().towel.spacing_m;
    int points = 0, uncovered = 0;
    for (double dx = -s.spec().plate_radius_m; dx <= s.spec().plate_radius_m; dx += 0.005)
      for (double dy = -s.spec().plate_radius_m; dy <= s.spec().plate_radius_m; dy += 0.005) {
        if (std::hypot(dx, dy) > s.spec().plate_radius_m) continue;
        ++points;
        bool under = false;
        for (const auto& n : nodes)
          under =
              under || (n.z() > top && std::hypot(n.x() - p.x() - dx, n.y() - p.y() - dy) <= reach);
        uncovered += !under;
      }
    EXPECT_GT(points, 800);
    EXPECT_EQ(uncovered, 0) << "seed " << seed;
    // Draped: the towel's edges reach down to the table around the plate.
    double low = 1.0;
    for (const auto& n : nodes) low = std::min(low, n.z());
    EXPECT_LT(low, s.spec().towel.node_radius_m + 0.002) << "seed " << seed;
  }
}

TEST(LemonToPinkPlate, CheckFailsAtResetAndWithTheLemonBesideThePlate) {
  Scene s(2);
  const auto at_reset = s.task->check(s.robot);
  EXPECT_TRUE(at_reset.has_criterion);
  EXPECT_FALSE(at_reset.success);
  EXPECT_DOUBLE_EQ(at_reset.progress, 0.0) << at_reset.details.dump();
  s.towel_away();
  const auto p = s.plate_at();
  // On the table just outside the plate's rim.
  s.put_lemon(p.x(), p.y() + s.spec().plate_radius_m + 0.035, 1e-4);
  s.robot.hold(0.3);
  const auto beside = s.task->check(s.robot);
  EXPECT_FALSE(beside.success) << beside.details.dump();
  EXPECT_NEAR(beside.progress, 1.0 / 3.0, 1e-6);  // uncovered only
  // On the plate but too near its rim.
  s.put_lemon(p.x() + s.spec().plate_radius_m - 0.01, p.y(), s.spec().plate_height_m + 1e-4);
  s.robot.hold(0.3);
  EXPECT_FALSE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
}

TEST(LemonToPinkPlate, CheckSucceedsWithTheLemonRestingOnThePlateGrippersOpen) {
  Scene s(3);
  const auto p = s.plate_at();
  // The lemon on the towel that still covers the plate sits too high.
  s.put_lemon(p.x(), p.y(), s.spec().plate_height_m + 2 * s.spec().towel.node_radius_m + 1e-4);
  s.robot.hold(0.4);
  EXPECT_FALSE(s.task->check(s.robot).success) << s.task->check(s.robot).details.dump();
  s.towel_away();
  const auto q = s.plate_at();
  s.put_lemon(q.x() + 0.02, q.y() - 0.01, s.spec().plate_height_m + 1e-4);
  s.robot.hold(0.4);
  const auto c = s.task->check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  EXPECT_DOUBLE_EQ(c.progress, 1.0);
}

TEST(LemonToPinkPlate, TheOracleSucceedsAndTheLemonHeldOverThePlateIsNotYetSuccess) {
  Scene s(1);
  // Checked when the oracle is about to release: the carry is done, the lemon still in the fingers.
  std::optional<TaskCheck> held;
  const auto r = run_oracle(s, [&](const std::string& reply) {
    if (!held && reply.find("the lemon rests on the pink plate; release") != std::string::npos)
      held = s.task->check(s.robot);
  });
  EXPECT_EQ(std::string(agent::to_string(r.model_outcome)), "done") << r.message;
  const auto c = s.task->check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  EXPECT_TRUE(c.details["plate_uncovered"].get<bool>());
  // From the scene: the lemon's base on the plate's top.
  const double top = s.plate_at().z() + s.spec().plate_height_m;
  EXPECT_NEAR(s.robot.body("lemon").pose.position.z(), top, 0.004);

  ASSERT_TRUE(held.has_value()) << "the oracle never released the lemon";
  ASSERT_TRUE(held->details["lemon_touched_by_robot"].get<bool>()) << held->details.dump(1);
  EXPECT_FALSE(held->success);
  EXPECT_NEAR(held->progress, 2.0 / 3.0, 1e-6) << held->details.dump(1);
}

TEST(LemonToPinkPlate, NoopFails) {
  Scene s(6);
  s.robot.hold(1.0);
  const auto c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_LT(c.progress, 1.0);
  EXPECT_FALSE(c.details["plate_uncovered"].get<bool>()) << c.details.dump(1);
}

// Counts the pixels of two frames that differ by more than 24 in some channel.
int differing_pixels(const perception::Image& a, const perception::Image& b) {
  int n = 0;
  for (std::size_t i = 0; i + 2 < a.rgb.size(); i += 3) {
    int d = 0;
    for (int k = 0; k < 3; ++k)
      d = std::max(d, std::abs(static_cast<int>(a.rgb[i + k]) - static_cast<int>(b.rgb[i + k])));
    n += d > 24;
  }
  return n;
}

// The plate's pink: red high, green low, blue between.
int pink_pixels(const perception::Image& img) {
  int n = 0;
  for (std::size_t i = 0; i + 2 < img.rgb.size(); i += 3) {
    const int r = img.rgb[i], g = img.rgb[i + 1], b = img.rgb[i + 2];
    n += r > 150 && r - g > 50 && b - g > 20;
  }
  return n;
}

std::map<std::string, perception::Image> frames(SimRobot& robot) {
  std::map<std::string, perception::Image> out;
  for (auto& f : robot.capture()) out[f.camera] = f.image;
  return out;
}

TEST(LemonToPinkPlate, ThePlateIsInvisibleInEveryCameraAtReset) {
  Scene s(0, true);
  const auto with_plate = frames(s.robot);
  ASSERT_EQ(with_plate.size(), 3u);
  // The same scene with the plate's geoms transparent.
  mjModel* m = const_cast<mjModel*>(s.robot.model());
  const int body = mj_name2id(m, mjOBJ_BODY, "plate");
  std::vector<float> alpha;
  for (int g = 0; g < m->ngeom; ++g)
    if (m->geom_bodyid[g] == body) {
      alpha.push_back(m->geom_rgba[4 * g + 3]);
      m->geom_rgba[4 * g + 3] = 0.0f;
    }
  ASSERT_FALSE(alpha.empty());
  const auto without_plate = frames(s.robot);
  for (const auto& [camera, image] : with_plate) {
    const auto& other = without_plate.at(camera);
    ASSERT_EQ(image.rgb.size(), other.rgb.size());
    EXPECT_LE(differing_pixels(image, other), 3) << camera;
    EXPECT_LE(pink_pixels(image), 3) << camera;
  }
  // Control: the towel moved away, the plate is there to see in the top camera.
  std::size_t k = 0;
  for (int g = 0; g < m->ngeom; ++g)
    if (m->geom_bodyid[g] == body) m->geom_rgba[4 * g + 3] = alpha[k++];
  s.towel_away();
  const auto uncovered = frames(s.robot);
  EXPECT_GT(pink_pixels(uncovered.at("top")), 200);
  EXPECT_GT(differing_pixels(uncovered.at("top"), with_plate.at("top")), 200);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
