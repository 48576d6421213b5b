// One arm's kinematic model from URDF: the immutable description FK, Jacobians and IK share.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"

namespace gptpolicy::kinematics {

struct KdlChain;  // kinematics/kdl_chain.hpp

using Jacobian = Eigen::Matrix<double, 6, Eigen::Dynamic>;

struct JointLimits {
  Eigen::VectorXd lower;     //!< rad
  Eigen::VectorXd upper;     //!< rad
  Eigen::VectorXd velocity;  //!< rad/s, from the URDF
  Eigen::VectorXd effort;    //!< N m, from the URDF
};

//! Kinematic chain from base_link to tip_link (the calibrated TCP), read from the URDF through
//! urdfdom into a KDL chain. Immutable after loading: one model serves many threads.
class ArmModel {
 public:
  //! Throws std::runtime_error naming the file and what is wrong (parse error, missing link).
  static ArmModel from_urdf_file(const std::filesystem::path& path, const std::string& base_link,
                                 const std::string& tip_link);
  static ArmModel from_urdf_string(const std::string& xml, const std::string& base_link,
                                   const std::string& tip_link, const std::string& origin = "URDF");

  //! The same chain with a fixed tool frame after its tip (a calibrated TCP on the flange:
  //! tool is the TCP's pose in the tip frame); link_name names the new tip.
  ArmModel with_tool(const geometry::Pose& tool, const std::string& link_name) const;
  int dof() const { return static_cast<int>(names_.size()); }
  const std::vector<std::string>& joint_names() const { return names_; }
  const JointLimits& limits() const { return limits_; }
  //! The chain's links, base first: base_link, then each segment's child link to the tip.
  const std::vector<std::string>& link_names() const { return link_names_; }
  //! Each link's frame in the base frame at q, in link_names() order (out[0] is the base,
  //! the identity); out is resized. Same transforms as fk() (the last entry is the tip).
  void link_frames(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& out) const;
  //! Largest distance from the first joint axis origin to the tip over any configuration (bound).
  double reach() const { return reach_; }
  const Eigen::Vector3d& shoulder() const { return shoulder_; }

  //! TCP pose in the base frame.
  geometry::Pose fk(const Eigen::VectorXd& q) const;
  //! TCP pose and geometric Jacobian [linear; angular] in the base frame at the TCP origin.
  void fk_jacobian(const Eigen::VectorXd& q, geometry::Pose& tip, Jacobian& jacobian) const;
  //! True when every joint is within its bounds (plus tol).
  bool within_limits(const Eigen::VectorXd& q, double tol = 0.0) const;

 private:
  enum class JointType { fixed, revolute, prismatic };
  struct Step {
    JointType type;
    Eigen::Vector3d origin;  //!< joint origin in the segment's parent frame
    Eigen::Vector3d axis;    //!< unit axis in the segment's parent frame
    Eigen::Isometry3d tip;   //!< segment frame at q = 0 in the parent frame
  };
  static Eigen::Isometry3d joint_motion(const Step& s, double q);
  std::vector<std::string> names_;
  std::vector<std::string> link_names_;
  std::vector<Step> steps_;
  JointLimits limits_;
  // KDL stays out of this header (kinematics/kdl_chain.hpp gives access); shared, immutable.
  std::shared_ptr<const KdlChain> kdl_;
  friend const KdlChain& kdl_chain_of(const ArmModel& model);
  double reach_ = 0.0;
  Eigen::Vector3d shoulder_ = Eigen::Vector3d::Zero();
};

}  // namespace gptpolicy::kinematics
