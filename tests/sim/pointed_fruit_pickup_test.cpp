#include "gptpolicy/sim/tasks/pointed_fruit_pickup.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <set>

#include "gptpolicy/agent/episode.hpp"
#include "gptpolicy/providers/offline.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "gptpolicy/sim/hand_gestures.hpp"
#include "gptpolicy/sim/renderer.hpp"
#include "support/null_observer.hpp"

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

struct Scene {
  std::unique_ptr<Task> task = make_task("pointed_fruit_pickup");
  const PointedFruitTask& fruit = dynamic_cast<const PointedFruitTask&>(*task);
  SimRobot robot;
  std::uint32_t seed;
  explicit Scene(std::uint32_t s, bool cameras = false, int width = 160, int height = 120)
      : robot(robot::load_robot_profile("yam"), task->objects_xml(),
              {.image_width = width, .image_height = height, .cameras = cameras}),
        seed(s) {
    task->reset(robot, seed);
  }
  const PointedFruitSpec& spec() const { return fruit.spec(); }
  // A fruit set down on the plate's middle region at (dx, dy) from its centre, as if placed.
  void put_on_plate(const std::string& name, double dx, double dy) {
    const auto plate = robot.body("plate").pose.position;
    geometry::Pose p;
    p.position = {plate.x() + dx, plate.y() + dy, plate.z() + spec().plate_height_m + 0.001};
    robot.set_body_pose(name, p);
  }
};

using test::NullObserver;

int hand_body(const SimRobot& r) { return mj_name2id(r.model(), mjOBJ_BODY, kHumanHandBody); }

// MuJoCo contacts now with a hand geom on one side: the other geom's body names.
std::vector<std::string> hand_contacts(SimRobot& r) {
  const mjModel* m = r.model();
  const mjData* d = r.data();
  const int hand = hand_body(r);
  std::vector<std::string> out;
  for (int i = 0; i < d->ncon; ++i) {
    const int b1 = m->geom_bodyid[d->contact[i].geom1], b2 = m->geom_bodyid[d->contact[i].geom2];
    if (b1 == hand || b2 == hand) out.push_back(mj_id2name(m, mjOBJ_BODY, b1 == hand ? b2 : b1));
  }
  return out;
}

// The index finger's tip and direction in the world, from the simulation's hand pose.
std::pair<Eigen::Vector3d, Eigen::Vector3d> finger(SimRobot& r) {
  const int b = hand_body(r);
  const mjData* d = r.data();
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> rot(d->xmat + 9 * b);
  return {Eigen::Vector3d(d->xpos + 3 * b), rot.col(0)};
}

TEST(PointedFruitPickup, IsAnInteractiveHriTaskWithAnOracleAndDocumentedThresholds) {
  const auto task = make_task("pointed_fruit_pickup");
  const auto& spec = dynamic_cast<const PointedFruitTask&>(*task).spec();
  EXPECT_EQ(task->info().kind, "pointed_fruit");
  EXPECT_TRUE(task->supports("hri"));
  EXPECT_TRUE(task->info().interactive);
  EXPECT_GE(task->info().offline_think_time_s, 1.5);
  EXPECT_LE(task->info().offline_think_time_s, 2.0);
  EXPECT_TRUE(task->has_oracle());
  EXPECT_NE(task->instruction().find("OK"), std::string::npos);
  // Arrange fruit's four and the orange.
  std::set<std::string> names;
  for (const auto& f : spec.fruits) names.insert(f.name);
  EXPECT_EQ(names, (std::set<std::string>{"apple", "lemon", "banana", "strawberry", "orange"}));
  const auto& t = task->info().thresholds;
  EXPECT_DOUBLE_EQ(t["rest_height_tolerance_m"].get<double>(), spec.rest_height_tolerance_m);
  EXPECT_DOUBLE_EQ(t["edge_margin_m"].get<double>(), spec.edge_margin_m);
  EXPECT_DOUBLE_EQ(t["tilt_tolerance_rad"].get<double>(), spec.tilt_tolerance_rad);
  EXPECT_DOUBLE_EQ(t["still_after_ok_m"].get<double>(), spec.still_after_ok_m);
  EXPECT_DOUBLE_EQ(t["arm_clearance_m"].get<double>(), spec.partner.arm_clearance_m);
  EXPECT_DOUBLE_EQ(t["withdrawn_min_z_m"].get<double>(), spec.partner.withdrawn_min_z_m);
  for (int k = 0; k < 3; ++k) {
    EXPECT_DOUBLE_EQ(t["workspace_min_m"][k].get<double>(), spec.partner.workspace_min[k]);
    EXPECT_DOUBLE_EQ(t["workspace_max_m"][k].get<double>(), spec.partner.workspace_max[k]);
  }
}

TEST(PointedFruitPickup, TheOrderIsSeededTwoToFourDistinctFruits) {
  const auto task = make_task("pointed_fruit_pickup");
  const auto& t = dynamic_cast<const PointedFruitTask&>(*task);
  std::set<std::vector<std::string>> orders;
  std::set<std::size_t> sizes;
  for (std::uint32_t seed = 0; seed < 20; ++seed) {
    const auto order = t.pointing_order(seed);
    EXPECT_EQ(order, t.pointing_order(seed));
    EXPECT_GE(order.size(), 2u);
    EXPECT_LE(order.size(), 4u);
    EXPECT_EQ(std::set<std::string>(order.begin(), order.end()).size(), order.size());
    orders.insert(order);
    sizes.insert(order.size());
  }
  EXPECT_GE(orders.size(), 15u);
  EXPECT_EQ(sizes, (std::set<std::size_t>{2, 3, 4}));
}

// The partner alone, the arms at home: each pointed fruit is put on the plate by hand when the
// hand has left, as a robot would. Seed 0 points at three fruits.
TEST(PointedFruitPickup, ThePartnerPointsInOrderTouchesNothingAndEndsWithTheOkSign) {
  Scene s(0);
  const auto order = s.fruit.pointing_order(s.seed);
  ASSERT_EQ(order.size(), 3u);
  auto actor = s.task->make_actor(s.robot, s.seed);
  auto& partner = dynamic_cast<PointingPartner&>(*actor);
  s.robot.set_scene_actor(actor.get());
  EXPECT_FALSE(s.robot.human_in_workspace());  // at rest, off the table
  std::vector<std::string> pointed, touched;
  double ok_since = -1;
  bool ok_over_table = false, rest_out_of_workspace = true;
  std::vector<double> fingertip_gap, aim_error;
  s.robot.set_observer(0.02, [&](SimRobot& r) {
    for (const auto& b : hand_contacts(r)) touched.push_back(b);
    const std::string at = partner.pointing_at();
    if (!at.empty()) {
      EXPECT_TRUE(r.human_in_workspace());
      if (pointed.empty() || pointed.back() != at) pointed.push_back(at);
      const auto [tip, dir] = finger(r);
      const Eigen::Vector3d fruit =
          r.body(at).pose.position + Eigen::Vector3d(0, 0, s.fruit.fruit(at).grasp_height_m);
      fingertip_gap.push_back((fruit - tip).norm());
      aim_error.push_back(std::acos(std::clamp(dir.dot((fruit - tip).normalized()), -1.0, 1.0)));
    }
    if (hand_gesture(r) == HandGesture::ok && ok_since < 0) ok_since = r.now();
    if (hand_gesture(r) == HandGesture::ok) {
      const Eigen::Vector3d ring(r.data()->xpos + 3 * hand_body(r));
      ok_over_table = ok_over_table || (ring.z() > 0.15 && std::abs(ring.x() - 0.45) < 0.1);
    }
    if (hand_gesture(r) == HandGesture::grasp && r.human_in_workspace())
      rest_out_of_workspace = false;
  });
  int placed = 0;
  for (int k = 0; k < 400 && !partner.finished(); ++k) {
    s.robot.hold(0.25);
    const std::string target = partner.shown_target();
    if (!target.empty() && !s.robot.human_in_workspace() && !s.fruit.on_plate(s.robot, target)) {
      const double a = 2 * M_PI * placed / 3.0;
      s.put_on_plate(target, 0.05 * std::cos(a), 0.05 * std::sin(a));
      ++placed;
    }
  }
  ASSERT_TRUE(partner.finished()) << partner.record();
  EXPECT_EQ(pointed, order);
  EXPECT_TRUE(touched.empty()) << touched.front();
  ASSERT_FALSE(fingertip_gap.empty());
  for (double g : fingertip_gap) {
    EXPECT_GE(g, 0.08);
    EXPECT_LE(g, 0.15);
  }
  for (double e : aim_error) EXPECT_LT(e, 0.02);
  EXPECT_GT(ok_since, 0.0);
  EXPECT_TRUE(ok_over_table);
  EXPECT_TRUE(rest_out_of_workspace);
  EXPECT_FALSE(s.robot.human_in_workspace());
  const json rec = partner.record();
  ASSERT_EQ(rec["points"].size(), order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    const json& p = rec["points"][i];
    EXPECT_EQ(p["fruit"], order[i]);
    // Human-like timing: a reaction of 1-3 s, a move in of 2-4 s, a hold of 3-5 s.
    EXPECT_GE(p["start_s"].get<double>() - p["cue_s"].get<double>(), 1.0 - 0.03);
    EXPECT_LE(p["start_s"].get<double>() - p["cue_s"].get<double>(), 3.0 + 0.03);
    EXPECT_GE(p["pointing_from_s"].get<double>() - p["start_s"].get<double>(), 2.0 - 0.03);
    EXPECT_GE(p["withdraw_s"].get<double>() - p["pointing_from_s"].get<double>(), 3.0 - 0.03);
  }
  EXPECT_NEAR(rec["ok"]["begun_s"].get<double>(), ok_since, 0.03);
  const auto messages = partner.take_messages();
  ASSERT_EQ(messages.size(), 1u);
  EXPECT_EQ(messages[0].text, "That was the last one.");

  // The arms never moved: success. A fruit that was not pointed at on the plate fails.
  TaskCheck c = s.task->check(s.robot);
  EXPECT_TRUE(c.success) << c.details;
  std::string other;
  for (const auto& f : s.spec().fruits)
    if (std::find(order.begin(), order.end(), f.name) == order.end()) other = f.name;
  s.put_on_plate(other, 0.0, 0.0);
  s.robot.hold(0.3);
  c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.details["other_fruits_on_plate"], 1);
  EXPECT_NEAR(c.progress, 2.0 / 3.0, 1e-9);
}

TEST(PointedFruitPickup, AnArmThatMovesAfterTheOkSignFails) {
  Scene s(2);
  // The OK sign shown straight away (the monitor reads the gesture from the model).
  set_hand_gesture(s.robot, HandGesture::ok);
  for (const auto& f : s.fruit.pointing_order(s.seed)) s.put_on_plate(f, 0, 0);
  s.robot.hold(0.05);
  EXPECT_EQ(s.task->check(s.robot).details["ok_shown"], true);
  Eigen::VectorXd q = s.robot.profile().home_joints;
  q[0] += 0.2;
  s.robot.set_arm_joints(0, q);
  s.robot.hold(0.05);
  const TaskCheck c = s.task->check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_GT(c.details["tcp_motion_after_ok_m"].get<double>(), s.spec().still_after_ok_m);
}

// Skin pixels of a frame: where it differs from the same frame with the hand painted green
// (the shadows and everything else are the same in both).
std::vector<bool> hand_mask(Renderer& renderer, SimRobot& r, int camera) {
  mjModel* m = const_cast<mjModel*>(r.model());
  const auto shown = shown_hand_geoms(r);
  const perception::Image skin = renderer.render(r.data(), camera);
  std::vector<float> saved;
  for (int g : shown) {
    for (int k = 0; k < 4; ++k) saved.push_back(m->geom_rgba[4 * g + k]);
    m->geom_rgba[4 * g + 0] = 0.0f;
    m->geom_rgba[4 * g + 1] = 1.0f;
    m->geom_rgba[4 * g + 2] = 0.0f;
  }
  const perception::Image green = renderer.render(r.data(), camera);
  for (std::size_t i = 0; i < shown.size(); ++i)
    for (int k = 0; k < 4; ++k) m->geom_rgba[4 * shown[i] + k] = saved[4 * i + k];
  std::vector<bool> mask(static_cast<std::size_t>(skin.width * skin.height));
  for (std::size_t p = 0; p < mask.size(); ++p) {
    int diff = 0;
    for (int c = 0; c < 3; ++c) diff += std::abs(skin.rgb[3 * p + c] - green.rgb[3 * p + c]);
    mask[p] = diff > 60;
  }
  return mask;
}

// Pixels not in the mask, inside its bounding box, that no path of such pixels connects to the
// box's border: the holes in the hand's silhouette.
int hole_pixels(const std::vector<bool>& mask, int w, int h) {
  int x0 = w, x1 = -1, y0 = h, y1 = -1;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      if (mask[static_cast<std::size_t>(y * w + x)]) {
        x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
  if (x1 < 0) return 0;
  std::vector<bool> outside(mask.size(), false);
  std::vector<std::pair<int, int>> stack;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x)
      if ((x == x0 || x == x1 || y == y0 || y == y1) && !mask[static_cast<std::size_t>(y * w + x)])
        stack.push_back({x, y});
  while (!stack.empty()) {
    const auto [x, y] = stack.back();
    stack.pop_back();
    const auto i = static_cast<std::size_t>(y * w + x);
    if (x < x0 || x > x1 || y < y0 || y > y1 || mask[i] || outside[i]) continue;
    outside[i] = true;
    stack.push_back({x + 1, y});
    stack.push_back({x - 1, y});
    stack.push_back({x, y + 1});
    stack.push_back({x, y - 1});
  }
  int holes = 0;
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      const auto i = static_cast<std::size_t>(y * w + x);
      holes += !mask[i] && !outside[i];
    }
  return holes;
}

TEST(PointedFruitPickup, TheOkSignIsDistinguishableFromPointingInTheImages) {
  Scene s(2, true, 640, 480);
  const auto& a = s.spec().partner;
  Renderer renderer(s.robot.model(), 640, 480);
  const int top = mj_name2id(s.robot.model(), mjOBJ_CAMERA, "top");
  const int side = mj_name2id(s.robot.model(), mjOBJ_CAMERA, kHumanViewCamera);
  // Pointing at the first fruit from the human's side, as the partner does.
  const std::string target = s.fruit.pointing_order(s.seed)[0];
  const Eigen::Vector3d fruit = s.robot.body(target).pose.position + Eigen::Vector3d(0, 0, 0.02);
  const Eigen::Vector3d tip = fruit + 0.1 * Eigen::Vector3d(0.75, 0.0, 0.66).normalized();
  set_hand_gesture(s.robot, HandGesture::point);
  set_hand_pose(s.robot, pointing_pose(tip, fruit));
  s.robot.step(1);
  const auto point_top = hand_mask(renderer, s.robot, top);
  const auto point_side = hand_mask(renderer, s.robot, side);
  const auto model = renderer.camera_model(s.robot.data(), top);
  // The OK sign where the partner shows it.
  HandKeyframe ok;
  ok.position = a.ok_position;
  ok.yaw = M_PI;
  set_hand_gesture(s.robot, HandGesture::ok);
  set_hand_pose(s.robot, ok);
  s.robot.step(1);
  const auto ok_top = hand_mask(renderer, s.robot, top);
  const auto ok_side = hand_mask(renderer, s.robot, side);

  const int area = static_cast<int>(std::count(ok_top.begin(), ok_top.end(), true));
  EXPECT_GT(area, 500);
  // The ring: a hole of 2.7 cm across in the OK hand; none in the pointing hand.
  EXPECT_GT(hole_pixels(ok_top, 640, 480), 60);
  EXPECT_LT(hole_pixels(point_top, 640, 480), 10);
  EXPECT_GT(hole_pixels(ok_side, 640, 480), 15);
  EXPECT_LT(hole_pixels(point_side, 640, 480), 10);
  // The pointing hand: a thin finger reaching towards the fruit, its skin nearest the fruit
  // within 1.5 cm of the fingertip's pixel and only a finger wide there.
  const Eigen::Vector2d f = *model.project(fruit), t = *model.project(tip);
  double nearest = 1e9;
  Eigen::Vector2d nearest_px;
  for (int y = 0; y < 480; ++y)
    for (int x = 0; x < 640; ++x)
      if (point_top[static_cast<std::size_t>(y * 640 + x)] &&
          (Eigen::Vector2d(x, y) - f).norm() < nearest) {
        nearest = (Eigen::Vector2d(x, y) - f).norm();
        nearest_px = {x, y};
      }
  const double px_per_m = (f - *model.project(fruit + Eigen::Vector3d(0, 0.1, 0))).norm() / 0.1;
  EXPECT_LT((nearest_px - t).norm(), 0.015 * px_per_m);
  // Across the finger's axis 2 cm behind the tip: skin over at most 2.5 cm.
  const Eigen::Vector2d axis = (t - f).normalized(), across(-axis.y(), axis.x());
  const Eigen::Vector2d probe = t + 0.02 * px_per_m * axis;
  int width = 0;
  for (double o = -0.06 * px_per_m; o <= 0.06 * px_per_m; o += 1.0) {
    const Eigen::Vector2d q = probe + o * across;
    const int x = static_cast<int>(std::lround(q.x())), y = static_cast<int>(std::lround(q.y()));
    if (x >= 0 && x < 640 && y >= 0 && y < 480)
      width += point_top[static_cast<std::size_t>(y * 640 + x)];
  }
  EXPECT_GT(width, 0);
  EXPECT_LT(width, 0.025 * px_per_m);
}

// The scripted oracle through the episode runner with the partner acting and the task's offline
// think time held after each reply (as `gptpolicy run --policy scripted` does). Each decision's
// state when it is asked (qpos and time) goes to `states`, to compare runs.
struct OracleRun {
  agent::EpisodeResult result;
  TaskCheck check;
  json partner;
  std::vector<std::vector<double>> states;
  std::vector<std::string> hand_touched;  //!< bodies the hand touched, over every physics step
};

// The partner, watched after each of its steps for contacts of the hand.
class WatchedPartner : public PointingPartner {
 public:
  WatchedPartner(const PointedFruitTask& task, SimRobot& robot, std::uint32_t seed,
                 std::vector<std::string>& touched)
      : PointingPartner(task, robot, seed), touched_(touched) {}
  void step(SimRobot& robot) override {
    PointingPartner::step(robot);
    for (const auto& b : hand_contacts(robot)) touched_.push_back(b);
  }

 private:
  std::vector<std::string>& touched_;
};

OracleRun run_oracle(std::uint32_t seed, int max_decisions) {
  Scene s(seed, true);
  OracleRun run;
  auto actor = std::make_unique<WatchedPartner>(s.fruit, s.robot, seed, run.hand_touched);
  s.robot.set_scene_actor(actor.get());
  const auto oracle = s.task->make_oracle(s.robot);
  providers::ScriptedProvider p([&] {
    std::vector<double> state(s.robot.data()->qpos, s.robot.data()->qpos + s.robot.model()->nq);
    state.push_back(s.robot.now());
    run.states.push_back(state);
    return oracle->next_reply();
  });
  NullObserver obs;
  run.result = agent::EpisodeRunner(s.robot, p, obs,
                                    {.instruction = s.task->instruction(),
                                     .max_decisions = max_decisions,
                                     .think_time = agent::ThinkTime::fixed,
                                     .think_time_s = s.task->info().offline_think_time_s})
                   .run();
  run.check = s.task->check(s.robot);
  run.partner = actor->record();
  return run;
}

// Seed 5 points at two fruits.
TEST(PointedFruitPickup, TheOracleSucceedsAndTheSameSeedAndThinkTimeGiveTheSameEpisode) {
  const OracleRun full = run_oracle(5, 60);
  EXPECT_EQ(full.result.model_outcome, agent::ModelOutcome::done) << full.result.message;
  EXPECT_TRUE(full.check.success) << full.check.details;
  EXPECT_EQ(full.partner["order"].size(), 2u);
  EXPECT_TRUE(full.partner["finished"].get<bool>() || full.partner["ok"].is_object());
  // The done came after the OK sign began, and nothing moved after it.
  EXPECT_TRUE(full.check.details["ok_shown"].get<bool>());
  EXPECT_LE(full.check.details["tcp_motion_after_ok_m"].get<double>(), 0.001);
  // The hand never touched an arm or a fruit while the arms worked around it.
  EXPECT_TRUE(full.hand_touched.empty()) << full.hand_touched.front();
  // A second run of the first 10 decisions (the first point and the pick under way): the same
  // states at every decision.
  const OracleRun part = run_oracle(5, 10);
  ASSERT_EQ(part.states.size(), 10u);
  for (std::size_t k = 0; k < part.states.size(); ++k)
    EXPECT_EQ(part.states[k], full.states[k]) << k;
  EXPECT_EQ(part.partner["points"][0], full.partner["points"][0]);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
