// The safety layer in the executor against the simulator (issue 16): requests that would drive
// the arms into each other, the wrist into the table or a TCP out of its workspace are refused
// and nothing moves; with the checks off the same requests touch (contacts counted here from
// MuJoCo's contact list); the monitor stops what the plan check let through; contacts that
// pushed a joint past its limit never leave the episode stuck.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cstdlib>

#include "gptpolicy/agent/executor.hpp"
#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::agent {
namespace {

using nlohmann::json;

// Contacts between a geom under "<a>_base" and one under "<b>_base" (or the named world geom).
int contacts_between(const sim::SimRobot& r, const std::string& a, const std::string& b) {
  const mjModel* m = r.model();
  const mjData* d = const_cast<sim::SimRobot&>(r).data();
  const auto root_of = [&](int geom) { return m->body_rootid[m->geom_bodyid[geom]]; };
  const int ra = mj_name2id(m, mjOBJ_BODY, (a + "_base").c_str());
  const int rb = mj_name2id(m, mjOBJ_BODY, (b + "_base").c_str());
  const int gb = mj_name2id(m, mjOBJ_GEOM, b.c_str());
  int n = 0;
  for (int i = 0; i < d->ncon; ++i) {
    const int g1 = d->contact[i].geom1, g2 = d->contact[i].geom2;
    const auto is_b = [&](int g) { return rb >= 0 ? root_of(g) == rb : g == gb; };
    // The base sits on the table: against the world only the moving links count.
    const auto is_a = [&](int g) {
      return root_of(g) == ra && (rb >= 0 || m->geom_bodyid[g] != ra);
    };
    n += (is_a(g1) && is_b(g2)) || (is_a(g2) && is_b(g1));
  }
  return n;
}

struct Fixture {
  std::unique_ptr<sim::Task> task = sim::make_task("arrange_t_shape");
  robot::RobotProfile profile;
  sim::SimRobot robot;
  EpisodeSafety safety;
  Executor executor;
  int arm_arm = 0, arm_table = 0;  //!< physics steps with contacts, counted here

  explicit Fixture(robot::RobotProfile p = robot::load_robot_profile("yam"))
      : profile(p),
        robot(p, task->objects_xml(), {.cameras = false}),
        safety(robot.profile()),
        executor(robot, &safety) {
    task->reset(robot, 0);
    robot.set_task_monitor([this](sim::SimRobot& r) {
      arm_arm += contacts_between(r, "left", "right") > 0;
      arm_table += contacts_between(r, "left", "table") + contacts_between(r, "right", "table") > 0;
    });
    robot.set_safety_monitor(&safety.monitor());
    safety.reset();
  }
  ~Fixture() { robot.set_safety_monitor(nullptr); }

  std::vector<Eigen::VectorXd> joints() {
    std::vector<Eigen::VectorXd> q;
    for (const auto& s : robot.measure()) q.push_back(s.joint_pos);
    return q;
  }
  // A move_to with targets in each arm's base frame given from a world point (null: stays).
  protocol::ToolCall move_to_world(std::optional<Eigen::Vector3d> left,
                                   std::optional<Eigen::Vector3d> right,
                                   std::optional<Eigen::Quaterniond> rot = {}) {
    protocol::MoveTo m;
    const auto state = robot.measure();
    const std::array<std::optional<Eigen::Vector3d>, 2> world = {left, right};
    for (size_t a = 0; a < 2; ++a) {
      if (!world[a]) {
        m.target.push_back(std::nullopt);
        continue;
      }
      geometry::Pose p;
      p.position = profile.arms[a].base_in_world.inverse().transform(*world[a]);
      p.orientation = rot ? *rot : state[a].tcp.orientation;
      m.target.push_back(p);
    }
    return {"move_to", json::object(), m};
  }
  protocol::ToolCall move_to_base(int arm, const geometry::Pose& p) {
    protocol::MoveTo m;
    m.target.assign(2, std::nullopt);
    m.target[static_cast<size_t>(arm)] = p;
    return {"move_to", json::object(), m};
  }
};

// Largest joint change between two measurements (rad).
double moved(const std::vector<Eigen::VectorXd>& a, const std::vector<Eigen::VectorXd>& b) {
  double m = 0.0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, (a[i] - b[i]).cwiseAbs().maxCoeff());
  return m;
}

// Both grippers to the table centre: the collision.
const Eigen::Vector3d kCentre(0.32, 0.0, 0.12);

// The gripper pointing down, pushed 5 cm into the table in front of the left arm (deeper than
// the fingertips' contact zone allows).
const Eigen::Vector3d kIntoTable(0.3, 0.25, -0.05);
const Eigen::Vector3d kAboveTable(0.3, 0.25, 0.15);
const Eigen::Quaterniond kToolDown(0, 0, 1, 0);  // w x y z: half a turn about y

TEST(ExecutorSafety, BothGrippersToTheTableCentreAreRefusedAndNothingMoves) {
  Fixture f;
  const auto before = f.joints();
  const auto ex = f.executor.execute(f.move_to_world(kCentre, kCentre), 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::rejected) << ex.result.result.dump();
  EXPECT_EQ(ex.result.rejection->reason, protocol::Reason::motion_not_executed);
  const std::string why = ex.result.result.value("safety_reason", "");
  EXPECT_TRUE(why == "collision" || why == "clearance") << ex.result.result.dump();
  EXPECT_NE(ex.result.result.value("body_a", "").find("left"), std::string::npos);
  EXPECT_NE(ex.result.result.value("body_b", "").find("right"), std::string::npos);
  f.robot.hold(0.3);
  EXPECT_LT(moved(before, f.joints()), 2e-3);  // at rest: nothing was sent
  EXPECT_EQ(f.arm_arm, 0);
  EXPECT_EQ(f.safety.status_json()["rejections"][why], 1);
  EXPECT_TRUE(f.safety.status_json()["collision_checked"].get<bool>());
}

TEST(ExecutorSafety, WithTheChecksOffTheSameRequestCollidesTheArms) {
  setenv(kDisableSafetyEnv, "1", 1);
  Fixture f;
  unsetenv(kDisableSafetyEnv);
  f.robot.set_safety_interventions(f.safety.interventions());
  EXPECT_FALSE(f.safety.plan_checks());
  const auto ex = f.executor.execute(f.move_to_world(kCentre, kCentre), 0);
  EXPECT_EQ(ex.result.status, protocol::ResultStatus::executed) << ex.result.result.dump();
  EXPECT_GT(f.arm_arm, 0) << "the check is what prevents the contact";
  EXPECT_GT(f.safety.monitor().counters().arm_arm_contacts, 0);
  EXPECT_EQ(f.safety.monitor().counters().interventions, 0);
  EXPECT_FALSE(f.safety.status_json()["collision_checked"].get<bool>());
}

TEST(ExecutorSafety, TheMonitorStopsWhatThePlanCheckLetThroughAndTheArmsEndApart) {
  Fixture f;
  f.safety.set_plan_checks(false);  // the monitor alone
  const auto ex = f.executor.execute(f.move_to_world(kCentre, kCentre), 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::executed) << ex.result.result.dump();
  ASSERT_TRUE(ex.result.execution_feedback.contains("safety_stop"))
      << ex.result.execution_feedback.dump();
  EXPECT_EQ(f.safety.monitor().counters().interventions, 1);
  f.robot.hold(0.5);
  EXPECT_EQ(contacts_between(f.robot, "left", "right"), 0) << "the arms end apart";
  EXPECT_EQ(f.safety.status_json()["interventions"], 1);
}

// The profile with only the scene's table (assets/scenes/tabletop.xml) as a contact zone: no
// workspace box, whose floor would refuse the wrist first.
robot::RobotProfile with_table() {
  auto profile = robot::load_robot_profile("yam");
  profile.safety.obstacles.clear();
  profile.safety.workspace.clear();
  safety::Obstacle table;
  table.name = "table";
  table.pose.position = {0.3, 0.0, -0.02};
  table.half_extents = {0.45, 0.65, 0.02};
  table.contact_zone = true;
  profile.safety.obstacles.push_back(table);
  profile.safety.mounted_links = {"base", "link_1"};  // they sit on the table
  return profile;
}

TEST(ExecutorSafety, TheWristIntoTheTableIsRefusedAndWithTheChecksOffItTouches) {
  {
    Fixture f(with_table());
    const auto above = f.executor.execute(f.move_to_world(kAboveTable, std::nullopt, kToolDown), 0);
    ASSERT_EQ(above.result.status, protocol::ResultStatus::executed) << above.result.result.dump();
    f.robot.hold(1.0);
    const auto before = f.joints();
    const auto ex = f.executor.execute(f.move_to_world(kIntoTable, std::nullopt, kToolDown), 1);
    ASSERT_EQ(ex.result.status, protocol::ResultStatus::rejected) << ex.result.result.dump();
    EXPECT_TRUE(ex.result.result.contains("safety_reason")) << ex.result.result.dump();
    EXPECT_NE(ex.result.result.value("body_b", "").find("scene/table"), std::string::npos)
        << ex.result.result.dump();
    f.robot.hold(0.3);
    EXPECT_LT(moved(before, f.joints()), 2e-3);  // at rest: nothing was sent
    EXPECT_EQ(f.arm_table, 0);
  }
  Fixture f(with_table());
  f.safety.set_plan_checks(false);
  f.safety.set_interventions(false);
  f.robot.set_safety_interventions(false);
  ASSERT_EQ(
      f.executor.execute(f.move_to_world(kAboveTable, std::nullopt, kToolDown), 0).result.status,
      protocol::ResultStatus::executed);
  EXPECT_EQ(f.arm_table, 0);
  const auto ex = f.executor.execute(f.move_to_world(kIntoTable, std::nullopt, kToolDown), 1);
  EXPECT_EQ(ex.result.status, protocol::ResultStatus::executed) << ex.result.result.dump();
  EXPECT_GT(f.arm_table, 0) << "the check is what prevents the contact";
}

TEST(ExecutorSafety, ATcpOutsideItsWorkspaceIsRefusedAndWithoutTheBoxItGoesThere) {
  auto profile = robot::load_robot_profile("yam");
  safety::WorkspaceBox box;
  box.min_xyz = {0.05, -0.5, 0.0};
  box.max_xyz = {0.38, 0.5, 0.5};
  profile.safety.workspace["left"] = box;
  Fixture f(profile);
  const auto before = f.joints();
  geometry::Pose far = f.robot.measure()[0].tcp;
  far.position = {0.45, 0.0, 0.15};
  const auto ex = f.executor.execute(f.move_to_base(0, far), 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::rejected) << ex.result.result.dump();
  EXPECT_EQ(ex.result.result.value("safety_reason", ""), "workspace");
  f.robot.hold(0.3);
  EXPECT_LT(moved(before, f.joints()), 2e-3);  // at rest: nothing was sent

  f.safety.set_plan_checks(false);
  const auto moved = f.executor.execute(f.move_to_base(0, far), 1);
  ASSERT_EQ(moved.result.status, protocol::ResultStatus::executed) << moved.result.result.dump();
  EXPECT_GT(f.robot.measure()[0].tcp.position.x(), box.max_xyz.x());
}

TEST(ExecutorSafety, CheckPathReportsTheVerdictAndWhetherItWouldBeRefused) {
  Fixture f;
  protocol::CheckPath c;
  c.poses = {std::get<protocol::MoveTo>(f.move_to_world(kCentre, kCentre).request).target};
  const auto ex = f.executor.execute({"check_path", json::object(), c}, 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::answered);
  EXPECT_TRUE(ex.result.result["collision_checked"].get<bool>());
  EXPECT_TRUE(ex.result.result["would_be_refused"].get<bool>());
  EXPECT_TRUE(ex.result.result["safety"]["collision_checked"].get<bool>());

  const auto home = f.robot.measure();
  geometry::Pose up = home[0].tcp;
  up.position.z() += 0.03;
  protocol::CheckPath ok;
  ok.poses = {{up, std::nullopt}};
  const auto fine = f.executor.execute({"check_path", json::object(), ok}, 0);
  EXPECT_TRUE(fine.result.result["accepted"].get<bool>()) << fine.result.result.dump();
  EXPECT_FALSE(fine.result.result["would_be_refused"].get<bool>());
}

// A joint pushed past its limit (as by a contact), and a target reachable inside the limits.
struct PushedJoint {
  Eigen::VectorXd q;
  geometry::Pose target;
};
PushedJoint push_joint(Fixture& f, int joint, double past) {
  const auto& l = f.profile.model.limits();
  Eigen::VectorXd inside = f.profile.home_joints;
  inside[joint] = l.upper[joint] - 0.02;
  PushedJoint p;
  p.q = inside;
  p.q[joint] = l.upper[joint] + past;
  p.target = f.profile.model.fk(inside);
  p.target.position.z() += 0.02;
  f.robot.set_arm_joints(0, p.q);
  return p;
}

TEST(ExecutorRecovery, AJointSlightlyPastItsLimitStillPlansAndExecutes) {
  Fixture f;
  const auto p = push_joint(f, 5, 0.03);
  ASSERT_FALSE(f.profile.model.within_limits(f.joints()[0], 1e-6));
  const auto ex = f.executor.execute(f.move_to_base(0, p.target), 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::executed) << ex.result.result.dump();
  EXPECT_FALSE(ex.fault) << ex.result.execution_feedback.dump();
  EXPECT_FALSE(ex.result.result.contains("recovery"));
  EXPECT_TRUE(f.profile.model.within_limits(f.joints()[0], 1e-3));
  EXPECT_LT((f.robot.measure()[0].tcp.position - p.target.position).norm(), 0.01);
}

TEST(ExecutorRecovery, AJointFarPastItsLimitIsMovedBackAndTheNextRequestSucceeds) {
  Fixture f;
  const auto p = push_joint(f, 5, 0.25);
  const auto ex = f.executor.execute(f.move_to_base(0, p.target), 0);
  ASSERT_EQ(ex.result.status, protocol::ResultStatus::executed) << ex.result.result.dump();
  EXPECT_FALSE(ex.fault);
  const auto& rec = ex.result.result["recovery"];
  EXPECT_TRUE(rec["executed"].get<bool>()) << rec.dump();
  EXPECT_EQ(rec["joints"]["left"], json::array({6}));
  EXPECT_FALSE(ex.result.result["request_executed"].get<bool>());
  EXPECT_NE(ex.result.result["message"].get<std::string>().find("may be sent again"),
            std::string::npos);
  // Measured independently: back inside, within the recovery margin plus tracking.
  const auto q = f.joints()[0];
  const auto& l = f.profile.model.limits();
  EXPECT_LT(q[5], l.upper[5]);
  EXPECT_GT(q[5], l.upper[5] - 0.05);
  EXPECT_EQ(f.safety.recoveries(), 1);
  const auto again = f.executor.execute(f.move_to_base(0, p.target), 1);
  ASSERT_EQ(again.result.status, protocol::ResultStatus::executed) << again.result.result.dump();
  EXPECT_FALSE(again.result.result.contains("recovery"));
  EXPECT_LT((f.robot.measure()[0].tcp.position - p.target.position).norm(), 0.01);
}

}  // namespace
}  // namespace gptpolicy::agent
