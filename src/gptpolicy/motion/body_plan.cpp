#include "gptpolicy/motion/body_plan.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::motion {

BodyPlan plan_body_motion(const Eigen::VectorXd& start, const Eigen::VectorXd& target,
                          const Eigen::VectorXd& speeds, double rate_hz) {
  BodyPlan p;
  p.rate_hz = rate_hz;
  const Eigen::VectorXd d = target - start;
  double T = 0.0;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    const double ti = 1.875 * std::abs(d[i]) / speeds[i];
    if (ti > T) T = ti, p.limiting_joint = static_cast<int>(i);
  }
  p.samples.push_back(start);
  if (T <= 0.0) return p;
  // A whole number of ticks, so the last sample is the target at rest.
  const int n = std::max(2, static_cast<int>(std::ceil(T * rate_hz - 1e-9)));
  p.duration_s = n / rate_hz;
  for (int k = 1; k <= n; ++k) {
    const double s = static_cast<double>(k) / n;
    const double blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);  // minimum jerk
    p.samples.push_back(k == n ? target : (start + blend * d).eval());
  }
  return p;
}

Eigen::VectorXd body_plan_peak_speeds(const BodyPlan& plan) {
  if (plan.samples.empty()) return {};
  Eigen::VectorXd peak = Eigen::VectorXd::Zero(plan.samples.front().size());
  for (size_t k = 1; k < plan.samples.size(); ++k)
    peak = peak.cwiseMax(((plan.samples[k] - plan.samples[k - 1]) * plan.rate_hz).cwiseAbs());
  return peak;
}

}  // namespace gptpolicy::motion
