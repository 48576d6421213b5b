#include "gptpolicy/safety/trajectory_check.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/kinematics/ik.hpp"
#include "safety_test_support.hpp"

namespace gptpolicy::safety {
namespace {

using namespace safety::testing;

// How far the lowest point of the URDF fingers lies above the TCP with the tool down, from the
// URDFs: YAM finger spheres end at link_6 z 0.087 + 0.01, the TCP is at z 0.1347; ARX X5
// finger spheres end at link6 x 0.14 + 0.008, the TCP at x 0.145.
double finger_above_tcp(const std::string& robot) { return robot == "yam" ? 0.0377 : -0.003; }
std::string fingertip_link(const std::string& robot) { return robot == "yam" ? "link_6" : "link6"; }

// A hand-made timed plan for the left arm: joints linear from `from` to `to` in n samples.
motion::Plan joint_plan(const Eigen::VectorXd& from, const Eigen::VectorXd& to, int n) {
  motion::Plan plan;
  plan.accepted = true;
  plan.arms.resize(2);
  plan.arms[0].arm = "left";
  plan.arms[0].moves = true;
  plan.arms[1].arm = "right";
  for (int i = 0; i <= n; ++i) {
    plan.arms[0].times.push_back(0.01 * i);
    plan.arms[0].joints.push_back(from + (to - from) * (double(i) / n));
  }
  plan.duration_s = 0.01 * n;
  return plan;
}

class Check : public ::testing::TestWithParam<std::string> {
 protected:
  const robot::RobotProfile& p = profile(GetParam());
  //! The profile's settings without workspace boxes: the geometry decides alone.
  SafetySettings geometry_only() const {
    SafetySettings s = p.safety;
    s.workspace.clear();
    return s;
  }
  SafetyVerdict check(const CollisionModel& m, const motion::Plan& plan,
                      const std::vector<Eigen::VectorXd>& measured) {
    CheckScratch scratch;
    return check_plan(m, plan, measured, scratch);
  }
  //! Joints with arm slot `arm`'s TCP at a world pose: where a plan from home ends, as the
  //! oracles get there.
  Eigen::VectorXd ik_world(int arm, const geometry::Pose& world) {
    std::vector<std::optional<geometry::Pose>> t(2);
    t[static_cast<size_t>(arm)] = in_base(p, arm, world);
    const auto plan = plan_to(p, t, home2(p));
    EXPECT_TRUE(plan.accepted) << plan.rejection->message;
    if (!plan.accepted) return p.home_joints;
    return plan.arms[static_cast<size_t>(arm)].joints.back();
  }
};

TEST_P(Check, HomeArmsPassAShortMoveOfBoth) {
  const auto m = model_of(p, p.safety);
  const auto home = home2(p);
  std::vector<std::optional<geometry::Pose>> t;
  for (int a = 0; a < 2; ++a) {
    auto tcp = p.model.fk(p.home_joints);
    tcp.position.z() -= 0.03;
    t.push_back(tcp);
  }
  const auto v = check(m, plan_to(p, t, home), home);
  EXPECT_TRUE(v.accepted) << (v.rejection ? v.rejection->message : "");
  EXPECT_FALSE(v.near_miss);
  EXPECT_GT(v.samples_checked, 2);
  const auto j = v.to_json();
  EXPECT_EQ(j["collision_checked"], true);
  EXPECT_EQ(j["samples_checked"], v.samples_checked);
  EXPECT_TRUE(j["minima"].is_array());
}

TEST_P(Check, TypicalGraspsAndTransportsOfTheTasksPass) {
  // Objects of the four tasks lie at world x 0.18..0.46, |y| <= 0.25; each arm works its side
  // (both at |y| = 0.07 at once bring the elbows within 1 cm: a real near miss).
  const auto m = model_of(p, p.safety);
  const auto home = home2(p);
  int planned = 0;
  for (double x : {0.2, 0.3, 0.42})
    for (double y : {0.11, 0.18, 0.25})
      for (double z : {0.0, 0.023, 0.08, 0.2}) {
        const auto plan = plan_to(
            p, {in_base(p, 0, tool_down({x, y, z})), in_base(p, 1, tool_down({x, -y, z}))}, home);
        if (!plan.accepted) continue;  // out of reach for the planner: nothing to check
        ++planned;
        CheckScratch scratch;
        const auto v = check_plan(m, plan, home, scratch);
        EXPECT_TRUE(v.accepted) << x << " " << y << " " << z << ": " << v.rejection->message;
      }
  EXPECT_GE(planned, 20);
}

TEST_P(Check, ArmDrivenIntoTheOtherIsRefusedWithThePair) {
  const auto m = model_of(p, p.safety);
  // The right gripper over the table centre; the left TCP sent to the same point.
  const std::vector<Eigen::VectorXd> home = {ik_world(0, tool_down({0.3, 0.15, 0.1})),
                                             ik_world(1, tool_down({0.3, 0.0, 0.1}))};
  const auto plan = plan_to(p, {in_base(p, 0, tool_down({0.3, 0.0, 0.1})), std::nullopt}, home);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto v = check(m, plan, home);
  ASSERT_FALSE(v.accepted);
  const auto& r = *v.rejection;
  EXPECT_TRUE(r.reason == SafetyRejectionReason::clearance ||
              r.reason == SafetyRejectionReason::collision);
  EXPECT_EQ(r.body_a.rfind("left/", 0), 0u) << r.body_a;
  EXPECT_EQ(r.body_b.rfind("right/", 0), 0u) << r.body_b;
  EXPECT_LT(r.distance_m, p.safety.min_separation_m);
  EXPECT_GT(r.sample, 0);
  EXPECT_GT(r.time_s, 0.0);
  EXPECT_LT(r.time_s, plan.duration_s + 1e-9);
  EXPECT_DOUBLE_EQ(r.limit, p.safety.min_separation_m);
  EXPECT_NE(r.message.find("keep the arms apart"), std::string::npos);
  EXPECT_EQ(v.to_json()["rejection"]["reason"], to_string(r.reason));
}

TEST_P(Check, ArmsCloserThanALargeMarginAreAClearanceRefusal) {
  // Both TCPs 0.16 m apart over the table centre: apart, but not by 0.2 m.
  SafetySettings s = p.safety;
  s.min_separation_m = s.near_miss_m = 0.2;
  const auto m = model_of(p, s);
  const auto home = home2(p);
  const auto plan = plan_to(
      p,
      {in_base(p, 0, tool_down({0.3, 0.08, 0.15})), in_base(p, 1, tool_down({0.3, -0.08, 0.15}))},
      home);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto v = check(m, plan, home);
  ASSERT_FALSE(v.accepted);
  EXPECT_EQ(v.rejection->reason, SafetyRejectionReason::clearance);
  EXPECT_GT(v.rejection->distance_m, 0.0);
  EXPECT_LT(v.rejection->distance_m, 0.2);
}

TEST_P(Check, WristIntoTheTableIsRefusedAgainstTheTable) {
  const auto m = model_of(p, geometry_only());
  // Tool pointing forward, horizontal; then the shoulder alone lowers the arm until the TCP is
  // 8 cm below the table top: fingertips and wrist go into the table.
  geometry::Pose forward;
  forward.position = {0.35, 0.25, 0.15};
  forward.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()));
  const Eigen::VectorXd start = ik_world(0, forward);
  Eigen::VectorXd end = start;
  const auto tcp_z = [&](const Eigen::VectorXd& q) {
    return (p.arms[0].base_in_world * p.model.fk(q)).position.z();
  };
  for (double step : {0.01, -0.01}) {
    end = start;
    while (tcp_z(end) > -0.08 && std::abs(end[1] - start[1]) < 1.0) end[1] += step;
    if (tcp_z(end) <= -0.08) break;
  }
  ASSERT_LE(tcp_z(end), -0.08);
  CheckScratch scratch;
  const auto v = check_plan(m, joint_plan(start, end, 50), {start, p.home_joints}, scratch);
  ASSERT_FALSE(v.accepted);
  EXPECT_TRUE(v.rejection->reason == SafetyRejectionReason::clearance ||
              v.rejection->reason == SafetyRejectionReason::collision);
  EXPECT_EQ(v.rejection->body_b, "scene/table");
  EXPECT_EQ(v.rejection->arm, "left");
  // At the end the wrist links behind the fingertip link are at the table too (arm_scene).
  CollisionScratch cs;
  const auto end_sep = m.separation({end, p.home_joints}, 0.03, cs).arm_scene;
  EXPECT_LT(end_sep.distance_m, p.safety.min_separation_m);
  EXPECT_EQ(end_sep.b.name, "scene/table");
  EXPECT_NE(end_sep.a.name, "left/" + fingertip_link(GetParam()));
}

TEST_P(Check, FingertipTouchingTheTableIsAcceptedPressingTwoCentimetresIsNot) {
  const auto m = model_of(p, geometry_only());
  const auto home = home2(p);
  const double above = finger_above_tcp(GetParam());
  // Fingertips 2 mm into the table top (z = 0): within the allowed 5 mm.
  const auto touch =
      plan_to(p, {in_base(p, 0, tool_down({0.3, 0.2, -above - 0.002})), std::nullopt}, home);
  ASSERT_TRUE(touch.accepted) << touch.rejection->message;
  const auto ok = check(m, touch, home);
  EXPECT_TRUE(ok.accepted) << ok.rejection->message;
  bool found = false;
  for (const auto& k : ok.minima)
    if (k.kind == "fingertip_zone") {
      found = true;
      EXPECT_EQ(k.body_a, "left/" + fingertip_link(GetParam()));
      EXPECT_EQ(k.body_b, "scene/table");
      // Distance reported with the allowed depth added: 5 mm - 2 mm.
      EXPECT_NEAR(k.distance_m, 0.003, 0.0015);
    }
  EXPECT_TRUE(found);
  const auto press =
      plan_to(p, {in_base(p, 0, tool_down({0.3, 0.2, -above - 0.02})), std::nullopt}, home);
  ASSERT_TRUE(press.accepted) << press.rejection->message;
  const auto no = check(m, press, home);
  ASSERT_FALSE(no.accepted);
  EXPECT_EQ(no.rejection->reason, SafetyRejectionReason::collision);
  EXPECT_EQ(no.rejection->body_a, "left/" + fingertip_link(GetParam()));
  EXPECT_EQ(no.rejection->body_b, "scene/table");
  EXPECT_LT(no.rejection->distance_m, 0.0);
}

TEST_P(Check, TcpAtTheTableSurfacePassesTwoCentimetresIntoItFails) {
  const auto m = model_of(p, p.safety);
  const auto home = home2(p);
  const auto at = plan_to(p, {in_base(p, 0, tool_down({0.3, 0.2, 0.0})), std::nullopt}, home);
  ASSERT_TRUE(at.accepted) << at.rejection->message;
  const auto ok = check(m, at, home);
  EXPECT_TRUE(ok.accepted) << ok.rejection->message;
  const auto into = plan_to(p, {in_base(p, 0, tool_down({0.3, 0.2, -0.02})), std::nullopt}, home);
  ASSERT_TRUE(into.accepted) << into.rejection->message;
  const auto no = check(m, into, home);
  ASSERT_FALSE(no.accepted);
  // YAM's URDF fingers end above its TCP, so the workspace floor refuses; the ARX fingertips
  // reach past the TCP and touch the table first.
  EXPECT_TRUE(no.rejection->reason == SafetyRejectionReason::workspace ||
              no.rejection->reason == SafetyRejectionReason::collision)
      << no.rejection->message;
  EXPECT_EQ(no.rejection->arm, "left");
}

TEST_P(Check, TcpOutsideItsWorkspaceBoxIsRefused) {
  SafetySettings s = geometry_only();
  s.workspace["left"].max_xyz = {1.0, 1.0, 0.12};
  const auto m = model_of(p, s);
  const std::vector<Eigen::VectorXd> home = {ik_world(0, tool_down({0.3, 0.25, 0.08})),
                                             p.home_joints};
  const auto plan = plan_to(p, {in_base(p, 0, tool_down({0.3, 0.25, 0.15})), std::nullopt}, home);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto v = check(m, plan, home);
  ASSERT_FALSE(v.accepted);
  EXPECT_EQ(v.rejection->reason, SafetyRejectionReason::workspace);
  EXPECT_EQ(v.rejection->arm, "left");
  EXPECT_DOUBLE_EQ(v.rejection->limit, 0.12);
  // Independently: the TCP at the refused instant is above the box.
  const double z = p.model.fk(motion::joints_at(plan.arms[0], v.rejection->time_s)).position.z();
  EXPECT_GT(z, 0.12);
}

TEST_P(Check, TcpTravelOverTheLimitIsRefused) {
  SafetySettings s = geometry_only();
  s.max_tcp_travel_m = 0.1;
  const auto m = model_of(p, s);
  const std::vector<Eigen::VectorXd> home = {ik_world(0, tool_down({0.3, 0.25, 0.15})),
                                             p.home_joints};
  const auto plan = plan_to(p, {in_base(p, 0, tool_down({0.15, 0.25, 0.15})), std::nullopt}, home);
  ASSERT_TRUE(plan.accepted) << plan.rejection->message;
  const auto v = check(m, plan, home);
  ASSERT_FALSE(v.accepted);
  EXPECT_EQ(v.rejection->reason, SafetyRejectionReason::tcp_travel);
  EXPECT_DOUBLE_EQ(v.rejection->limit, 0.1);
  // Path length up to the refused sample, from FK of the planned samples: past the limit.
  double travel = 0.0;
  Eigen::Vector3d last = p.model.fk(home[0]).position;
  for (size_t i = 1;
       i < plan.arms[0].times.size() && plan.arms[0].times[i] <= v.rejection->time_s + 1e-12; ++i) {
    const auto tcp = p.model.fk(plan.arms[0].joints[i]).position;
    travel += (tcp - last).norm();
    last = tcp;
  }
  EXPECT_GT(travel, 0.1);
  // The same move under the default limit passes.
  EXPECT_TRUE(check(model_of(p, geometry_only()), plan, home).accepted);
}

TEST_P(Check, JointLimitMarginIsKeptButAStartOutsideMayBackOut) {
  SafetySettings s = geometry_only();
  s.joint_limit_margin_rad = 0.2;
  const auto m = model_of(p, s);
  const auto home = home2(p);
  const auto& lim = p.model.limits();
  const int j = 3;  // the wrist joint: moving it alone keeps the arm clear of everything
  Eigen::VectorXd near = p.home_joints;
  near[j] = lim.upper[j] - 0.1;
  CheckScratch scratch;
  const auto v = check_plan(m, joint_plan(p.home_joints, near, 20), home, scratch);
  ASSERT_FALSE(v.accepted);
  EXPECT_EQ(v.rejection->reason, SafetyRejectionReason::joint_limit_margin);
  EXPECT_DOUBLE_EQ(v.rejection->limit, lim.upper[j] - 0.2);
  EXPECT_NE(v.rejection->message.find(p.model.joint_names()[j]), std::string::npos);
  // Measured 0.03 rad past the limit (after a contact): a plan back inside is accepted ...
  Eigen::VectorXd outside = p.home_joints;
  outside[j] = lim.upper[j] + 0.03;
  const auto back =
      check_plan(m, joint_plan(outside, p.home_joints, 20), {outside, p.home_joints}, scratch);
  EXPECT_TRUE(back.accepted) << back.rejection->message;
  // ... one going deeper is not.
  Eigen::VectorXd deeper = outside;
  deeper[j] = lim.upper[j] + 0.06;
  const auto worse =
      check_plan(m, joint_plan(outside, deeper, 20), {outside, p.home_joints}, scratch);
  ASSERT_FALSE(worse.accepted);
  EXPECT_EQ(worse.rejection->reason, SafetyRejectionReason::joint_limit_margin);
}

TEST_P(Check, StartingInContactMovingApartIsAcceptedMovingFurtherInIsNot) {
  const auto m = model_of(p, geometry_only());
  // Both grippers over the table centre, brought together until they just touch (as after a
  // contact in the simulator).
  const Eigen::VectorXd right = ik_world(1, tool_down({0.3, -0.05, 0.15}));
  std::vector<Eigen::VectorXd> start;
  double y = 0.1;
  CollisionScratch cs;
  for (; y > -0.05; y -= 0.002) {
    start = {ik_world(0, tool_down({0.3, y, 0.15})), right};
    if (m.separation(start, 0.03, cs).arm_arm.distance_m < 0.0) break;
  }
  const double d0 = m.separation(start, 0.03, cs).arm_arm.distance_m;
  ASSERT_LT(d0, 0.0);
  ASSERT_GT(d0, -0.01);
  const auto apart =
      plan_to(p, {in_base(p, 0, tool_down({0.3, y + 0.1, 0.15})), std::nullopt}, start);
  ASSERT_TRUE(apart.accepted) << apart.rejection->message;
  const auto ok = check(m, apart, start);
  EXPECT_TRUE(ok.accepted) << ok.rejection->message;
  ASSERT_FALSE(ok.minima.empty());
  EXPECT_DOUBLE_EQ(ok.min_separation_m, d0);  // the start is part of the plan, its closest
  EXPECT_TRUE(ok.near_miss);
  const auto in =
      plan_to(p, {in_base(p, 0, tool_down({0.3, y - 0.02, 0.15})), std::nullopt}, start);
  ASSERT_TRUE(in.accepted) << in.rejection->message;
  const auto no = check(m, in, start);
  ASSERT_FALSE(no.accepted);
  EXPECT_EQ(no.rejection->reason, SafetyRejectionReason::collision);
  EXPECT_EQ(no.rejection->body_a.rfind("left/", 0), 0u);
  EXPECT_EQ(no.rejection->body_b.rfind("right/", 0), 0u);
}

TEST_P(Check, UnacceptedPlansAreNotChecked) {
  const auto m = model_of(p, p.safety);
  motion::Plan plan;
  CheckScratch scratch;
  const auto v = check_plan(m, plan, home2(p), scratch);
  EXPECT_FALSE(v.accepted);
  EXPECT_FALSE(v.rejection);
  EXPECT_EQ(v.samples_checked, 0);
}

INSTANTIATE_TEST_SUITE_P(Profiles, Check, ::testing::Values("yam", "arx_x5"));

}  // namespace
}  // namespace gptpolicy::safety
