// ArmModel::link_frames (the collision model's link poses) against fk() and KDL's own forward
// kinematics of each segment.
#include <gtest/gtest.h>

#include <kdl/chainfksolverpos_recursive.hpp>
#include <random>

#include "gptpolicy/data_paths.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"
#include "gptpolicy/kinematics/kdl_chain.hpp"

namespace gptpolicy::kinematics {
namespace {

class LinkFrames : public ::testing::TestWithParam<std::string> {};

TEST_P(LinkFrames, MatchFkAtTheTipAndKdlAtEverySegment) {
  const std::string robot = GetParam();
  const auto model = ArmModel::from_urdf_file(asset_dir() / "robots" / robot / (robot + ".urdf"),
                                              robot == "yam" ? "base" : "base_link", "tcp");
  const auto& chain = kdl_chain_of(model).chain;
  ASSERT_EQ(model.link_names().size(), chain.getNrOfSegments() + 1);
  EXPECT_EQ(model.link_names().front(), robot == "yam" ? "base" : "base_link");
  EXPECT_EQ(model.link_names().back(), "tcp");
  KDL::ChainFkSolverPos_recursive kdl_fk(chain);
  std::mt19937 rng(7);
  std::vector<Eigen::Isometry3d> frames;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(model.dof());
    for (int j = 0; j < model.dof(); ++j)
      q[j] = std::uniform_real_distribution<double>(model.limits().lower[j],
                                                    model.limits().upper[j])(rng);
    model.link_frames(q, frames);
    ASSERT_EQ(frames.size(), model.link_names().size());
    EXPECT_TRUE(frames[0].isApprox(Eigen::Isometry3d::Identity()));
    const auto tip = model.fk(q);
    EXPECT_LT((frames.back().translation() - tip.position).norm(), 1e-12);
    EXPECT_LT((frames.back().linear() - tip.orientation.toRotationMatrix()).norm(), 1e-12);
    KDL::JntArray jq(model.dof());
    for (int j = 0; j < model.dof(); ++j) jq(j) = q[j];
    for (unsigned s = 0; s < chain.getNrOfSegments(); ++s) {
      KDL::Frame f;
      ASSERT_GE(kdl_fk.JntToCart(jq, f, static_cast<int>(s) + 1), 0);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(frames[s + 1].translation()[r], f.p(r), 1e-12) << s;
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(frames[s + 1].linear()(r, c), f.M(r, c), 1e-12);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, LinkFrames, ::testing::Values("yam", "arx_x5"));

}  // namespace
}  // namespace gptpolicy::kinematics
