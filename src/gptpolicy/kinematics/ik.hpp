// Inverse kinematics: damped least squares with joint bounds, accepted by residuals (Eq. 3, 4).
#pragma once

#include <string_view>

#include <Eigen/Core>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"

namespace gptpolicy::kinematics {

struct IkOptions {
  double numerical_tolerance_m = 1e-4;      //!< stop iterating below this position residual
  double numerical_tolerance_rad = 5e-4;    //!< ... and this rotation residual
  double execution_tolerance_m = 0.002;     //!< accept a solution at or below (Eq. 4)
  double execution_tolerance_rad = 0.0174533;
  int max_iterations = 100;
  double max_step_rad = 0.5;       //!< per-iteration joint step bound, for stability
  double rotation_weight_m = 0.2;  //!< metres per radian when weighing rotation against position
  //! Redundant arms (more than 6 joints): each step also moves this fraction of the way towards
  //! the middle of the joint ranges within the Jacobian's null space, so the elbow keeps away
  //! from its limits without disturbing the TCP. 0: minimum-norm steps only.
  double null_space_gain = 0.0;
  //! Redundant arms: a joint resting on a bound that a step would push further out is taken
  //! out of that step's Jacobian, so the other joints take over its share.
  bool release_bound_joints = true;
};

//! Why IK produced no acceptable solution.
enum class IkFailure {
  none,
  ik_residual,           //!< residual over the execution tolerance away from joint bounds
  ik_joint_limit,        //!< residual over tolerance with the solution pinned at a joint bound
  ik_unreachable,        //!< target farther from the shoulder than the arm can reach
  ik_seed_out_of_limits, //!< the seed (measured joints) is outside the joint bounds
  ik_non_finite,         //!< target or seed contains NaN or infinity
};

std::string_view to_string(IkFailure f);

struct IkResult {
  bool accepted = false;   //!< residuals within the execution tolerances
  bool converged = false;  //!< residuals within the numerical tolerances
  IkFailure failure = IkFailure::none;
  Eigen::VectorXd q;       //!< best solution found (within joint bounds)
  double error_m = 0.0;    //!< ||p(q) - p_target|| (Eq. 4)
  double error_rad = 0.0;  //!< ||Log(R_target^T R(q))||
  int iterations = 0;
};

//! Per-thread scratch for solve_ik (Jacobian and small matrices), reused across calls.
struct IkScratch {
  Jacobian jacobian;  //!< at the current iterate
  Jacobian trial;     //!< at a trial step
  Jacobian limited;   //!< redundant arms: the Jacobian without joints resting on a bound
};

//! q = IK(target; seed): from seed, damped least squares (Levenberg-Marquardt damping), updates
//! clipped to joint bounds; acceptance by execution tolerances, independent of convergence.
IkResult solve_ik(const ArmModel& model, const geometry::Pose& target, const Eigen::VectorXd& seed,
                  const IkOptions& options, IkScratch& scratch);

//! Residuals (m, rad) of q against target: Eq. 4.
std::pair<double, double> pose_residual(const ArmModel& model, const Eigen::VectorXd& q,
                                        const geometry::Pose& target);

}  // namespace gptpolicy::kinematics
