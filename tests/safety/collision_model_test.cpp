#include "gptpolicy/safety/collision_model.hpp"

#include <gtest/gtest.h>

#include "gptpolicy/kinematics/ik.hpp"
#include "gptpolicy/robot/robot_profile.hpp"
#include "safety_test_support.hpp"

namespace gptpolicy::safety {
namespace {

using testing::model_of;
using testing::profile;

class BothRobots : public ::testing::TestWithParam<std::string> {};

TEST_P(BothRobots, ArmsAtHomeAreApart) {
  const auto& p = profile(GetParam());
  const auto m = model_of(p, p.safety);
  CollisionScratch scratch;
  const auto sep = m.separation({p.home_joints, p.home_joints}, 0.05, scratch);
  ASSERT_TRUE(sep.arm_arm.valid);
  // The bases are 0.5 m apart and the arms point forward at home: far beyond every margin.
  EXPECT_GT(sep.arm_arm.distance_m, 0.1);
}

TEST_P(BothRobots, TcpsAtTheSamePointCollide) {
  const auto& p = profile(GetParam());
  const auto m = model_of(p, p.safety);
  // Both TCPs at the table centre between the arms, pointing down: IK per arm in its base frame.
  kinematics::IkScratch ik;
  std::vector<Eigen::VectorXd> q;
  for (const auto& arm : p.arms) {
    geometry::Pose target;
    target.position = Eigen::Vector3d(0.3, 0.0, 0.15);
    target.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitY()));
    const auto in_base = arm.base_in_world.inverse() * target;
    const auto r = kinematics::solve_ik(p.model, in_base, p.home_joints, {}, ik);
    ASSERT_TRUE(r.accepted) << arm.name << " " << r.error_m;
    q.push_back(r.q);
  }
  CollisionScratch scratch;
  const auto sep = m.separation(q, 0.05, scratch);
  ASSERT_TRUE(sep.arm_arm.valid);
  EXPECT_TRUE(sep.arm_arm.exact);
  EXPECT_LT(sep.arm_arm.distance_m, 0.0);
  EXPECT_EQ(sep.arm_arm.a.arm, 0);
  EXPECT_EQ(sep.arm_arm.b.arm, 1);
}

INSTANTIATE_TEST_SUITE_P(Profiles, BothRobots, ::testing::Values("yam", "arx_x5"));

}  // namespace
}  // namespace gptpolicy::safety
