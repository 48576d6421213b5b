#include "gptpolicy/kinematics/ik.hpp"

#include <Eigen/Cholesky>
#include <cmath>

#include "gptpolicy/geometry/so3.hpp"

namespace gptpolicy::kinematics {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;

// Error twist [p_target - p; Log(R_target R^T)] in the base frame, rotation weighted.
Vector6d error_twist(const geometry::Pose& tip, const geometry::Pose& target, double w) {
  Vector6d e;
  e.head<3>() = target.position - tip.position;
  e.tail<3>() = w * geometry::log_map(target.orientation * tip.orientation.conjugate());
  return e;
}

bool finite(const Eigen::VectorXd& v) { return v.allFinite(); }

}  // namespace

std::string_view to_string(IkFailure f) {
  switch (f) {
    case IkFailure::none: return "none";
    case IkFailure::ik_residual: return "ik_residual";
    case IkFailure::ik_joint_limit: return "ik_joint_limit";
    case IkFailure::ik_unreachable: return "ik_unreachable";
    case IkFailure::ik_seed_out_of_limits: return "ik_seed_out_of_limits";
    case IkFailure::ik_non_finite: return "ik_non_finite";
  }
  return "none";
}

std::pair<double, double> pose_residual(const ArmModel& model, const Eigen::VectorXd& q,
                                        const geometry::Pose& target) {
  const geometry::Pose p = model.fk(q);
  return {(p.position - target.position).norm(),
          geometry::angle_between(target.orientation, p.orientation)};
}

IkResult solve_ik(const ArmModel& model, const geometry::Pose& target, const Eigen::VectorXd& seed,
                  const IkOptions& opt, IkScratch& scratch) {
  IkResult res;
  const int n = model.dof();
  res.q = seed;
  if (seed.size() != n || !finite(seed) || !target.position.allFinite() ||
      !target.orientation.coeffs().allFinite()) {
    res.failure = IkFailure::ik_non_finite;
    res.error_m = res.error_rad = INFINITY;
    return res;
  }
  const auto& lim = model.limits();
  if (!model.within_limits(seed, 1e-9)) {
    res.failure = IkFailure::ik_seed_out_of_limits;
    std::tie(res.error_m, res.error_rad) = pose_residual(model, seed, target);
    return res;
  }
  const double w = opt.rotation_weight_m;
  geometry::Pose tip;
  model.fk_jacobian(res.q, tip, scratch.jacobian);
  Vector6d e = error_twist(tip, target, w);
  double cost = e.squaredNorm();
  double lambda = 1e-4;
  bool pinned = false;
  auto residuals = [&](const geometry::Pose& t) {
    res.error_m = (t.position - target.position).norm();
    res.error_rad = geometry::angle_between(target.orientation, t.orientation);
  };
  residuals(tip);
  Eigen::VectorXd q_try(n);
  const Eigen::VectorXd mid = 0.5 * (lim.lower + lim.upper);
  for (res.iterations = 0; res.iterations < opt.max_iterations; ++res.iterations) {
    if (res.error_m <= opt.numerical_tolerance_m && res.error_rad <= opt.numerical_tolerance_rad) {
      res.converged = true;
      break;
    }
    auto& jac = scratch.jacobian;
    jac.bottomRows<3>() *= w;
    const Eigen::Matrix<double, 6, 6> jjt = jac * jac.transpose();
    bool improved = false;
    while (lambda < 1e6) {
      Eigen::Matrix<double, 6, 6> a = jjt;
      a.diagonal().array() += lambda;
      auto ldlt = a.ldlt();
      Eigen::VectorXd dq = jac.transpose() * ldlt.solve(e);
      if (n > 6 && (opt.release_bound_joints || opt.null_space_gain > 0.0)) {
        // A redundant arm: a joint resting on a bound that the step would push further out is
        // taken out of the Jacobian, so the others take over its share (clamped, it would stall
        // the descent with the arm folded against that bound).
        Jacobian& jl = scratch.limited;
        jl = jac;
        Eigen::VectorXd z = opt.null_space_gain * (mid - res.q);
        for (int pass = 0; pass < n; ++pass) {
          bool blocked = false;
          for (int i = 0; i < n; ++i) {
            if (!opt.release_bound_joints || jl.col(i).isZero(0.0)) continue;
            const bool low = res.q[i] <= lim.lower[i] + 1e-9 && dq[i] < 0.0;
            const bool high = res.q[i] >= lim.upper[i] - 1e-9 && dq[i] > 0.0;
            if (low || high) jl.col(i).setZero(), z[i] = 0.0, blocked = true;
          }
          if (pass > 0 && !blocked) break;
          a = jl * jl.transpose();
          a.diagonal().array() += lambda;
          ldlt = a.ldlt();
          dq = jl.transpose() * ldlt.solve(e);
          // z projected on the null space: z - J^T (J J^T + lambda)^-1 J z (DLS pseudo-inverse).
          if (opt.null_space_gain > 0.0) dq += z - jl.transpose() * ldlt.solve(jl * z);
          if (!blocked && pass > 0) break;
        }
      }
      const double step = dq.cwiseAbs().maxCoeff();
      if (step > opt.max_step_rad) dq *= opt.max_step_rad / step;
      q_try = res.q + dq;
      pinned = false;
      for (int i = 0; i < n; ++i) {
        if (q_try[i] < lim.lower[i]) q_try[i] = lim.lower[i], pinned = true;
        if (q_try[i] > lim.upper[i]) q_try[i] = lim.upper[i], pinned = true;
      }
      geometry::Pose t_try;
      model.fk_jacobian(q_try, t_try, scratch.trial);
      const Vector6d e_try = error_twist(t_try, target, w);
      const double c_try = e_try.squaredNorm();
      if (c_try < cost) {
        res.q = q_try;
        e = e_try;
        cost = c_try;
        lambda = std::max(lambda * 0.2, 1e-9);
        residuals(t_try);
        std::swap(scratch.jacobian, scratch.trial);
        improved = true;
        break;
      }
      lambda *= 10.0;
    }
    if (!improved) break;  // no descent direction left: a local minimum or a bound
  }
  res.accepted =
      res.error_m <= opt.execution_tolerance_m && res.error_rad <= opt.execution_tolerance_rad;
  if (!res.accepted) {
    bool at_bound = pinned;
    for (int i = 0; i < n && !at_bound; ++i)
      at_bound = res.q[i] <= lim.lower[i] + 1e-9 || res.q[i] >= lim.upper[i] - 1e-9;
    const double distance = (target.position - model.shoulder()).norm();
    res.failure = distance > model.reach() ? IkFailure::ik_unreachable
                  : at_bound               ? IkFailure::ik_joint_limit
                                           : IkFailure::ik_residual;
  }
  return res;
}

}  // namespace gptpolicy::kinematics
