#include "gptpolicy/sim/stream_check.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace gptpolicy::sim {

std::string StreamViolation::message() const {
  std::ostringstream s;
  s << "the reference stream exceeds the joint " << joint + 1 << " " << quantity
    << " limit at tick " << sample << ": " << value << " > " << limit
    << (quantity == "velocity" ? " rad/s" : " rad/s^2");
  return s.str();
}

std::optional<StreamViolation> check_stream(const std::vector<Eigen::VectorXd>& stream,
                                            double period_s, const motion::JointRateLimits& limits,
                                            StreamTolerance tolerance,
                                            const std::vector<double>& knots) {
  if (stream.empty() || !(period_s > 0.0)) return std::nullopt;
  const int n = static_cast<int>(stream.size());
  // Mean spacing of the samples around each knot, in ticks (mirrored at the ends, at rest).
  std::vector<double> spread(knots.size(), 1.0);
  for (size_t m = 0; knots.size() > 1 && m < knots.size(); ++m) {
    const double before = m > 0 ? knots[m] - knots[m - 1] : knots[1] - knots[0];
    const double after = m + 1 < knots.size() ? knots[m + 1] - knots[m] : before;
    spread[m] = 0.5 * (before + after) / period_s;
  }
  auto allowance = [&](int k) {
    // Knots strictly inside the stencil: one on t_k-1 or t_k+1 turns no second difference here.
    const double from = (k - 1) * period_s + 1e-9, to = (k + 1) * period_s - 1e-9;
    double sum = 0.0;
    for (auto it = std::upper_bound(knots.begin(), knots.end(), from);
         it != knots.end() && *it < to; ++it)
      sum += spread[static_cast<size_t>(it - knots.begin())];
    return std::max(1.0, sum);
  };
  // Sample k of the padded stream: rest on the first before, on the last after.
  auto q = [&](int k) -> const Eigen::VectorXd& { return stream[std::clamp(k, 0, n - 1)]; };
  const Eigen::Index dof = stream.front().size();
  for (int k = -1; k < n; ++k) {
    const double knot_allowance = allowance(k);
    for (Eigen::Index j = 0; j < dof; ++j) {
      const double v = std::abs(q(k + 1)[j] - q(k)[j]) / period_s;
      // NaN fails the comparison, so the negation refuses it.
      if (!(v <= limits.velocity[j] * (1.0 + tolerance.velocity)))
        return StreamViolation{"velocity", k, static_cast<int>(j), v, limits.velocity[j]};
      const double a = std::abs(q(k + 1)[j] - 2.0 * q(k)[j] + q(k - 1)[j]) / (period_s * period_s);
      const double a_limit = limits.acceleration[j] * knot_allowance;
      if (!(a <= a_limit * (1.0 + tolerance.acceleration)))
        return StreamViolation{"acceleration", k, static_cast<int>(j), a, a_limit};
    }
  }
  return std::nullopt;
}

std::vector<Eigen::VectorXd> reference_stream(const motion::ArmPlan& arm, double period_s,
                                              double end_s) {
  std::vector<Eigen::VectorXd> out;
  if (arm.times.empty() || !(period_s > 0.0)) return out;
  const int n = static_cast<int>(std::ceil(end_s / period_s - 1e-9));
  out.reserve(static_cast<size_t>(std::max(n, 0)) + 1);
  for (int i = 0; i <= n; ++i) out.push_back(motion::joints_at(arm, i * period_s));
  return out;
}

}  // namespace gptpolicy::sim
