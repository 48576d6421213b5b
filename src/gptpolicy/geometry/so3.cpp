#include "gptpolicy/geometry/so3.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::geometry {

Eigen::Quaterniond canonical(const Eigen::Quaterniond& q) {
  if (q.w() < 0.0) return Eigen::Quaterniond(-q.w(), -q.x(), -q.y(), -q.z());
  return q;
}

Eigen::Vector3d log_map(const Eigen::Quaterniond& q_in) {
  const Eigen::Quaterniond q = canonical(q_in.normalized());
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  // atan2 keeps precision for both tiny and near-pi angles.
  const double angle = 2.0 * std::atan2(s, q.w());
  if (s < 1e-12) return 2.0 * v;  // first-order series: angle/sin(angle/2) -> 2
  return v * (angle / s);
}

Eigen::Quaterniond exp_map(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  const double half = 0.5 * angle;
  // sin(half)/angle, with its series near zero.
  const double k = angle < 1e-8 ? 0.5 - angle * angle / 48.0 : std::sin(half) / angle;
  Eigen::Quaterniond q(std::cos(half), k * w.x(), k * w.y(), k * w.z());
  return q.normalized();
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return log_map(a.conjugate() * b).norm();
}

Eigen::Quaterniond nlerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double s) {
  const double sign = a.dot(b) < 0.0 ? -1.0 : 1.0;
  Eigen::Vector4d c = (1.0 - s) * a.coeffs() + s * sign * b.coeffs();
  Eigen::Quaterniond q;
  q.coeffs() = c.normalized();
  return q;
}

namespace {

// Relative rotation taken on the shorter arc: log_map canonicalizes to w >= 0.
Eigen::Vector3d relative(const Eigen::Quaterniond& an, const Eigen::Quaterniond& bn) {
  return log_map(an.conjugate() * bn);
}

}  // namespace

bool slerp_uses_nlerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return relative(a.normalized(), b.normalized()).norm() < kNlerpThreshold;
}

Eigen::Quaterniond slerp(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b, double s) {
  const Eigen::Quaterniond an = a.normalized();
  const Eigen::Quaterniond bn = b.normalized();
  if (slerp_uses_nlerp(an, bn)) return nlerp(an, bn, s);  // one decision, tested on its own
  const Eigen::Vector3d rel = relative(an, bn);
  Eigen::Quaterniond q = an * exp_map(s * rel);
  q.normalize();
  return q;
}

}  // namespace gptpolicy::geometry
