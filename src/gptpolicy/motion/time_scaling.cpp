#include "gptpolicy/motion/time_scaling.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::motion {

DerivativeRatios derivative_ratios(const std::vector<double>& t,
                                   const std::vector<Eigen::VectorXd>& q,
                                   const JointRateLimits& lim) {
  DerivativeRatios r;
  const size_t n = std::min(t.size(), q.size());
  if (n < 2) return r;
  const Eigen::Index dof = q.front().size();
  std::vector<Eigen::VectorXd> v, a;
  std::vector<double> tv, ta;
  v.reserve(n - 1);
  for (size_t k = 0; k + 1 < n; ++k) {
    const double dt = t[k + 1] - t[k];
    v.push_back((q[k + 1] - q[k]) / dt);
    tv.push_back(0.5 * (t[k] + t[k + 1]));
    for (Eigen::Index i = 0; i < dof; ++i)
      r.velocity = std::max(r.velocity, std::abs(v.back()[i]) / lim.velocity[i]);
  }
  for (size_t k = 0; k + 1 < v.size(); ++k) {
    a.push_back((v[k + 1] - v[k]) / (tv[k + 1] - tv[k]));
    ta.push_back(0.5 * (tv[k] + tv[k + 1]));
    for (Eigen::Index i = 0; i < dof; ++i)
      r.acceleration = std::max(r.acceleration, std::abs(a.back()[i]) / lim.acceleration[i]);
  }
  for (size_t k = 0; k + 1 < a.size(); ++k) {
    const Eigen::VectorXd jk = (a[k + 1] - a[k]) / (ta[k + 1] - ta[k]);
    for (Eigen::Index i = 0; i < dof; ++i)
      r.jerk = std::max(r.jerk, std::abs(jk[i]) / lim.jerk[i]);
  }
  return r;
}

double stretch_factor(const DerivativeRatios& r, double margin) {
  const double a0 = std::max({1.0, r.velocity, std::sqrt(r.acceleration), std::cbrt(r.jerk)});
  return a0 > 1.0 ? margin * a0 : 1.0;
}

}  // namespace gptpolicy::motion
