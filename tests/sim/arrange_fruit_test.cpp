#include "gptpolicy/sim/tasks/arrange_fruit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>

namespace gptpolicy::sim::tasks {
namespace {

using nlohmann::json;

const FruitArrangementTask& fruit_task() {
  static const auto any = make_task("arrange_fruit");
  return dynamic_cast<const FruitArrangementTask&>(*any);
}

std::vector<double> qpos(SimRobot& r) { return {r.data()->qpos, r.data()->qpos + r.model()->nq}; }

// A fruit's pose on the table, as check() sees it; set without stepping the physics.
void put(SimRobot& robot, const std::string& name, double x, double y, double z, double yaw,
         double tilt = 0.0) {
  geometry::Pose pose;
  pose.position = {x, y, z};
  pose.orientation = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX());
  robot.set_body_pose(name, pose);
}

struct Scene {
  const FruitArrangementTask& task = fruit_task();
  SimRobot robot{robot::load_robot_profile("yam"), task.objects_xml(), {.cameras = false}};
  explicit Scene(std::uint32_t seed) { task.reset(robot, seed); }
  FruitLayout goal() const { return task.goal_layout(FruitArrangementTask::seed_of(robot)); }
};

TEST(ArrangeFruit, IsAFruitTaskWithAGoalImageAndAnOracle) {
  const auto& task = fruit_task();
  EXPECT_EQ(task.info().kind, "fruit");
  EXPECT_TRUE(task.has_oracle());
  EXPECT_TRUE(task.has_goal_image());
  EXPECT_NE(task.instruction_for("goal_image"), task.instruction());
  ASSERT_EQ(task.fruits().size(), 4u);
  std::vector<std::string> names;
  for (const auto& f : task.fruits()) {
    names.push_back(f.name);
    EXPECT_GT(f.footprint_m, 0.02) << f.name;
  }
  EXPECT_EQ(names, (std::vector<std::string>{"apple", "lemon", "banana", "strawberry"}));
  // The documented thresholds are the ones the check uses.
  const auto& t = task.info().thresholds;
  EXPECT_DOUBLE_EQ(t["relative_tolerance_m"].get<double>(), task.rule().relative_tolerance_m);
  EXPECT_DOUBLE_EQ(t["shift_tolerance_m"].get<double>(), task.rule().shift_tolerance_m);
  EXPECT_DOUBLE_EQ(t["rest_height_tolerance_m"].get<double>(), task.rule().rest_height_tolerance_m);
  EXPECT_DOUBLE_EQ(t["tilt_tolerance_rad"].get<double>(), task.rule().tilt_tolerance_rad);
  EXPECT_EQ(t["min_group"].get<int>(), task.rule().min_group);
}

// Every fruit fits in both grippers' pre-grasp gap (0.8 of each finger's travel, two fingers)
// across its body y, with 5 mm to spare on each side.
TEST(ArrangeFruit, EveryFruitFitsBetweenTheOpenFingers) {
  for (const char* robot_name : {"yam", "arx_x5"}) {
    const auto profile = robot::load_robot_profile(robot_name);
    SimRobot robot(profile, fruit_task().objects_xml(), {.cameras = false});
    const mjModel* m = robot.model();
    for (const auto& f : fruit_task().fruits()) {
      const int body = mj_name2id(m, mjOBJ_BODY, f.name.c_str());
      ASSERT_GE(body, 0);
      // Half-width across body y of the colliding geoms near the grasp point.
      double half = 0.0;
      for (int g = 0; g < m->ngeom; ++g) {
        if (m->geom_bodyid[g] != body || m->geom_contype[g] == 0) continue;
        const double* s = m->geom_size + 3 * g;
        const double y = std::abs(m->geom_pos[3 * g + 1]);
        if (std::abs(m->geom_pos[3 * g]) > 0.02) continue;  // away from the fingers
        const int type = m->geom_type[g];
        half = std::max(half, y + (type == mjGEOM_SPHERE || type == mjGEOM_CAPSULE ? s[0] : s[1]));
      }
      EXPECT_LT(2 * half, 2 * 0.8 * profile.gripper_travel_m - 0.01) << robot_name << " " << f.name;
      EXPECT_GT(2 * half, 0.02) << f.name;
    }
  }
}

TEST(ArrangeFruit, SameSeedSameSceneAndTheFruitsRestWithoutRolling) {
  Scene a(7), b(7);
  EXPECT_EQ(qpos(a.robot), qpos(b.robot));
  const auto before = qpos(a.robot);
  a.robot.hold(1.0);  // resting fruit stay where they are
  for (const auto& f : a.task.fruits()) {
    const auto p = a.robot.body(f.name).pose;
    EXPECT_LT(std::abs(p.position.z()), 0.002) << f.name;
    EXPECT_GT((p.orientation * Eigen::Vector3d::UnitZ()).z(), std::cos(0.05)) << f.name;
  }
  const auto after = qpos(a.robot);
  const int n = a.robot.model()->nq;
  const int first = n - 7 * 4;  // the four free joints come after the arms
  for (int i = first; i < n; ++i) EXPECT_NEAR(after[i], before[i], 1e-3) << i;
  Scene c(8);
  double moved = 0.0;
  for (const auto& f : a.task.fruits())
    moved += (a.robot.body(f.name).pose.position - c.robot.body(f.name).pose.position).norm();
  EXPECT_GT(moved, 0.05);
  EXPECT_EQ(FruitArrangementTask::seed_of(c.robot), 8u);
}

// The goal differs per seed, lies in its region with the fruits apart, and no fruit starts near
// any goal place.
TEST(ArrangeFruit, GoalLayoutsComeFromTheSeedAndStartsAreClearOfThem) {
  const auto& task = fruit_task();
  const auto& fruits = task.fruits();
  for (std::uint32_t seed = 0; seed < 30; ++seed) {
    const auto goal = task.goal_layout(seed), start = task.start_layout(seed);
    EXPECT_EQ(goal, task.goal_layout(seed));
    ASSERT_EQ(goal.size(), 4u);
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_GE(goal[i].x(), 0.24);
      EXPECT_LE(goal[i].x(), 0.40);
      EXPECT_LE(std::abs(goal[i].y()), 0.15);
      EXPECT_LE(std::abs(start[i].y()), 0.25);
      // One arm base (y = +-0.25) reaches both places within 0.44 m: no handover needed.
      bool one_arm = false;
      for (const double base_y : {0.25, -0.25})
        one_arm = one_arm || (std::hypot(start[i].x(), start[i].y() - base_y) <= 0.44 &&
                              std::hypot(goal[i].x(), goal[i].y() - base_y) <= 0.44);
      EXPECT_TRUE(one_arm) << seed << " " << fruits[i].name;
      for (std::size_t k = 0; k < 4; ++k) {
        const double reach = fruits[i].footprint_m + fruits[k].footprint_m;
        if (k != i) {
          EXPECT_GE((goal[i] - goal[k]).head<2>().norm(), reach) << seed;
          EXPECT_GE((start[i] - start[k]).head<2>().norm(), reach) << seed;
        }
        EXPECT_GE((start[i] - goal[k]).head<2>().norm(), reach) << seed;
      }
    }
  }
  EXPECT_GT((task.goal_layout(1)[0] - task.goal_layout(2)[0]).head<2>().norm(), 1e-3);
}

TEST(ArrangeFruit, CheckPassesOnTheGoalLayoutAndFailsOnTheStart) {
  Scene s(3);
  auto c = s.task.check(s.robot);
  EXPECT_TRUE(c.has_criterion);
  EXPECT_FALSE(c.success);
  EXPECT_EQ(c.progress, 0.0) << c.details.dump();
  s.task.place(s.robot, s.goal());
  s.robot.hold(0.3);
  c = s.task.check(s.robot);
  EXPECT_TRUE(c.success) << c.details.dump(1);
  EXPECT_EQ(c.progress, 1.0);
  EXPECT_LT(c.details["fruits"]["banana"]["relative_error_m"].get<double>(), 0.003);
  EXPECT_EQ(c.details["seed"], 3);
}

// The noop policy: nothing moves, the arms hold, the check fails on every seed tried.
TEST(ArrangeFruit, NoopFails) {
  Scene s(0);
  for (std::uint32_t seed : {0u, 5u}) {
    s.task.reset(s.robot, seed);
    s.robot.hold(2.0);
    const auto c = s.task.check(s.robot);
    EXPECT_FALSE(c.success) << seed;
    EXPECT_EQ(c.progress, 0.0) << seed;
  }
}

TEST(ArrangeFruit, HalfTheLayoutIsHalfTheProgress) {
  Scene s(4);
  const auto goal = s.goal();
  for (std::size_t i = 0; i < 2; ++i)
    put(s.robot, s.task.fruits()[i].name, goal[i].x(), goal[i].y(), 1e-4, goal[i].z());
  auto c = s.task.check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_DOUBLE_EQ(c.progress, 0.5) << c.details.dump(1);
  // One fruit alone has no relative position.
  s.task.reset(s.robot, 4);
  put(s.robot, "apple", goal[0].x(), goal[0].y(), 1e-4, goal[0].z());
  EXPECT_EQ(s.task.check(s.robot).progress, 0.0);
}

// A near miss just outside each threshold fails; just inside it passes (set without physics,
// so the numbers are exact).
class NearMiss : public ::testing::Test {
 protected:
  static Scene& scene() {
    static Scene shared(6);  // one simulator for every near miss; SetUp puts the goal back
    return shared;
  }
  Scene& s = scene();
  FruitLayout goal = s.goal();
  const FruitRule& rule = s.task.rule();
  void SetUp() override { put_layout({0, 0}); }
  void put_layout(const Eigen::Vector2d& shift) {
    for (std::size_t i = 0; i < goal.size(); ++i)
      put(s.robot, s.task.fruits()[i].name, goal[i].x() + shift.x(), goal[i].y() + shift.y(), 1e-4,
          goal[i].z());
  }
  bool success() { return s.task.check(s.robot).success; }
};

TEST_F(NearMiss, BaselineSucceeds) { EXPECT_TRUE(success()) << s.task.check(s.robot).details; }

TEST_F(NearMiss, RelativePosition) {
  // Moving one fruit by d moves the centroid by d/4: its residual is 3d/4.
  for (const double margin : {-0.002, 0.002}) {
    const double d = (rule.relative_tolerance_m + margin) * 4.0 / 3.0;
    put(s.robot, "lemon", goal[1].x() + d, goal[1].y(), 1e-4, goal[1].z());
    const auto c = s.task.check(s.robot);
    EXPECT_NEAR(c.details["fruits"]["lemon"]["relative_error_m"].get<double>(),
                rule.relative_tolerance_m + margin, 1e-6);
    EXPECT_EQ(c.success, margin < 0) << margin;
  }
}

TEST_F(NearMiss, Spacing) {
  // The whole layout spread 15 % wider around its centroid: the outer fruits leave tolerance.
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& g : goal) centroid += g.head<2>() / 4.0;
  double farthest = 0.0;
  for (const auto& g : goal) farthest = std::max(farthest, (g.head<2>() - centroid).norm());
  for (const double margin : {-0.002, 0.002}) {
    const double scale = 1.0 + (rule.relative_tolerance_m + margin) / farthest;
    for (std::size_t i = 0; i < 4; ++i) {
      const Eigen::Vector2d p = centroid + scale * (goal[i].head<2>() - centroid);
      put(s.robot, s.task.fruits()[i].name, p.x(), p.y(), 1e-4, goal[i].z());
    }
    EXPECT_EQ(success(), margin < 0) << margin;
  }
}

TEST_F(NearMiss, LayoutShift) {
  for (const double margin : {-0.005, 0.005}) {
    put_layout({rule.shift_tolerance_m + margin, 0.0});
    const auto c = s.task.check(s.robot);
    EXPECT_NEAR(c.details["layout_shift_m"].get<double>(), rule.shift_tolerance_m + margin, 1e-6);
    EXPECT_EQ(c.success, margin < 0) << margin;
  }
}

TEST_F(NearMiss, RestHeight) {
  for (const double margin : {-0.001, 0.001}) {
    put(s.robot, "banana", goal[2].x(), goal[2].y(), rule.rest_height_tolerance_m + margin,
        goal[2].z());
    EXPECT_EQ(success(), margin < 0) << margin;
  }
}

TEST_F(NearMiss, Tilt) {
  for (const double margin : {-0.02, 0.02}) {
    put(s.robot, "strawberry", goal[3].x(), goal[3].y(), 1e-4, goal[3].z(),
        rule.tilt_tolerance_rad + margin);
    EXPECT_EQ(success(), margin < 0) << margin;
  }
}

TEST_F(NearMiss, IdentitySwapped) {
  // The apple on the lemon's place and the lemon on the apple's: the layout is right, the fruit
  // not.
  put(s.robot, "apple", goal[1].x(), goal[1].y(), 1e-4, goal[1].z());
  put(s.robot, "lemon", goal[0].x(), goal[0].y(), 1e-4, goal[0].z());
  const auto c = s.task.check(s.robot);
  EXPECT_FALSE(c.success);
  EXPECT_LT(c.progress, 1.0);
}

TEST(ArrangeFruit, MatchLayoutGroupsOnlyUnderOneShiftWithinTolerance) {
  FruitRule rule;
  const std::vector<Eigen::Vector2d> goal = {{0.3, 0.1}, {0.3, -0.1}, {0.4, 0.0}, {0.25, 0.0}};
  const std::vector<bool> rest(4, true);
  // The whole layout 5 cm to the side: relative positions hold.
  std::vector<Eigen::Vector2d> now;
  for (const auto& g : goal) now.push_back(g + Eigen::Vector2d(0, 0.05));
  auto m = match_layout(now, goal, rest, rule);
  EXPECT_TRUE(m.success);
  EXPECT_EQ(m.best_group, 4);
  // Two fruits kept their relative position under a shift beyond tolerance: no group.
  now = {goal[0] + Eigen::Vector2d(0.1, 0),
         goal[1] + Eigen::Vector2d(0.1, 0),
         {0.5, 0.3},
         {0.5, -0.3}};
  m = match_layout(now, goal, rest, rule);
  EXPECT_FALSE(m.success);
  EXPECT_EQ(m.best_group, 0);
  // A fruit that is not resting does not count, even in place.
  now = goal;
  std::vector<bool> held = rest;
  held[2] = false;
  m = match_layout(now, goal, held, rule);
  EXPECT_FALSE(m.success);
  EXPECT_EQ(m.best_group, 3);
  EXPECT_DOUBLE_EQ(m.progress, 0.75);
  EXPECT_THROW(match_layout(now, {goal[0]}, rest, rule), std::invalid_argument);
}

TEST(ArrangeFruit, ABrokenSpecNamesTheFieldThatIsWrong) {
  std::ifstream in(std::string(GPTPOLICY_SOURCE_DIR) + "/assets/tasks/arrange_fruit.json");
  const json good = json::parse(in);
  EXPECT_NO_THROW(make_task_from_spec(good));
  auto message = [](const json& spec) {
    try {
      make_task_from_spec(spec);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  auto bad = good;
  bad["fruits"][1]["geoms"][0]["type"] = "torus";
  EXPECT_NE(message(bad).find("fruits[1].geoms[0].type"), std::string::npos) << message(bad);
  bad = good;
  bad["fruits"][0]["geoms"][0]["size"] = {0.02, "x"};
  EXPECT_NE(message(bad).find("fruits[0].geoms[0].size"), std::string::npos) << message(bad);
  bad = good;
  bad["fruits"][0]["geoms"][0]["pos"] = nullptr;
  EXPECT_NE(message(bad).find("fruits[0].geoms[0].pos"), std::string::npos) << message(bad);
  bad = good;
  bad["fruits"][2]["name"] = "apple";
  EXPECT_NE(message(bad).find("repeats"), std::string::npos) << message(bad);
  bad = good;
  bad["success"]["relative_tolerance_m"] = -1;
  EXPECT_NE(message(bad).find("success.relative_tolerance_m"), std::string::npos) << message(bad);
  bad = good;
  bad["success"]["min_group"] = 9;
  EXPECT_NE(message(bad).find("success.min_group"), std::string::npos) << message(bad);
  bad = good;
  bad["layout"]["goal"]["x"] = {0.4, 0.2};
  EXPECT_NE(message(bad).find("layout.goal.x"), std::string::npos) << message(bad);
  bad = good;
  bad["layout"]["start"] = {{"x", {0.3, 0.31}}, {"y", {0.0, 0.01}}};  // no room for four fruits
  EXPECT_NE(message(bad).find("\"layout\": the regions cannot hold"), std::string::npos)
      << message(bad);
  bad = good;
  bad["fruits"][0]["geoms"][0]["fromto"] = {0, 0, 0, 0, 0, 0.01};  // a sphere has no fromto
  EXPECT_NE(message(bad).find("is only for capsules"), std::string::npos) << message(bad);
  bad = good;
  bad["layout"]["workspace"]["reach_m"] = "far";
  EXPECT_NE(message(bad).find("layout.workspace.reach_m"), std::string::npos) << message(bad);
  bad = good;
  bad.erase("fruits");
  EXPECT_NE(message(bad).find("\"fruits\": is missing"), std::string::npos) << message(bad);
}

TEST(ArrangeFruit, CheckOfASceneItDidNotResetIsAnError) {
  SimRobot robot(robot::load_robot_profile("yam"), fruit_task().objects_xml(), {.cameras = false});
  EXPECT_THROW(fruit_task().check(robot), std::logic_error);
}

// render_goal shows the layout the check compares against: it matches a render of the fruits
// placed at goal_layout(seed) far better than another seed's goal.
TEST(ArrangeFruit, GoalImageShowsTheCheckedLayout) {
  const auto& task = fruit_task();
  const auto profile = robot::load_robot_profile("yam");
  const auto goal5 = task.render_goal(profile, 5, 160, 120);
  const auto goal9 = task.render_goal(profile, 9, 160, 120);
  SimRobot robot(profile, task.objects_xml(), {.image_width = 160, .image_height = 120});
  task.reset(robot, 5);
  task.place(robot, task.goal_layout(FruitArrangementTask::seed_of(robot)));
  robot.hold(0.2);
  ASSERT_TRUE(task.check(robot).success);
  perception::Image live;
  for (const auto& f : robot.capture())
    if (f.camera == "top") live = f.image;
  ASSERT_EQ(live.rgb.size(), goal5.rgb.size());
  const auto diff = [](const perception::Image& a, const perception::Image& b) {
    double sum = 0.0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i)
      sum += std::abs(static_cast<int>(a.rgb[i]) - static_cast<int>(b.rgb[i]));
    return sum / static_cast<double>(a.rgb.size());
  };
  EXPECT_LT(diff(live, goal5), 1.0);
  EXPECT_GT(diff(live, goal9), 3.0 * diff(live, goal5) + 0.5);
}

}  // namespace
}  // namespace gptpolicy::sim::tasks
