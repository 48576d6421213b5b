#include "gptpolicy/motion/path.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::motion {
namespace {

// ceil that forgives rounding just above an integer (0.08 / 0.08 * 100 is 100, not 101).
int ceil_count(double x) { return static_cast<int>(std::ceil(x - 1e-9)); }

// The per-axis / rot6d count: the largest axis change over its step, the largest component
// change over its step. The components change non-linearly along the SLERP, so the count is
// raised until every sample-to-sample component change is within the step (a component moves
// at most as fast as the angle, so angle / step samples always suffice).
int per_axis_count(const geometry::Pose& from, const geometry::Pose& to, const SamplingLimits& l) {
  const double dp = (to.position - from.position).cwiseAbs().maxCoeff();
  const double dr = (rot6d(to.orientation) - rot6d(from.orientation)).cwiseAbs().maxCoeff();
  const int position = ceil_count(dp / l.translation_step_m);
  int n = std::max(position, ceil_count(dr / l.rotation_step_rot6d));
  const int bound = std::max(n, ceil_count(geometry::rotation_distance(from, to) /
                                           l.rotation_step_rot6d));
  while (n < bound) {
    double worst = 0.0;
    Eigen::Matrix<double, 6, 1> prev = rot6d(from.orientation);
    for (int k = 1; k <= n; ++k) {
      const auto c = rot6d(geometry::interpolate(from, to, static_cast<double>(k) / n).orientation);
      worst = std::max(worst, (c - prev).cwiseAbs().maxCoeff());
      prev = c;
    }
    if (worst <= l.rotation_step_rot6d * (1.0 + 1e-9)) break;
    n = std::min(bound, std::max(n + 1, ceil_count(n * worst / l.rotation_step_rot6d)));
  }
  return n;
}

}  // namespace

Eigen::Matrix<double, 6, 1> rot6d(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  Eigen::Matrix<double, 6, 1> out;
  out << r.col(0), r.col(1);
  return out;
}

int segment_sample_count(const geometry::Pose& from, const geometry::Pose& to,
                         const SamplingLimits& l) {
  if (l.per_axis_rot6d) {
    if (geometry::translation_distance(from, to) <= 1e-12 &&
        geometry::rotation_distance(from, to) <= 1e-12)
      return 0;
    return std::max(1, per_axis_count(from, to, l));
  }
  const double d = geometry::translation_distance(from, to);
  const double th = geometry::rotation_distance(from, to);
  if (d <= 1e-12 && th <= 1e-12) return 0;
  const int geometric = std::max(ceil_count(d / l.translation_step_m),
                                 ceil_count(th / l.rotation_step_rad));
  const int temporal = std::max(ceil_count(d / l.linear_speed_mps * l.rate_hz),
                                ceil_count(th / l.angular_speed_radps * l.rate_hz));
  return std::max({1, geometric, temporal});
}

double segment_min_duration(const geometry::Pose& from, const geometry::Pose& to,
                            const SamplingLimits& l) {
  // One sample per tick: at 10 Hz, 0.003 m per axis is 0.03 m/s per coordinate.
  if (l.per_axis_rot6d) return std::max(1, per_axis_count(from, to, l)) / l.rate_hz;
  return std::max(geometry::translation_distance(from, to) / l.linear_speed_mps,
                  geometry::rotation_distance(from, to) / l.angular_speed_radps);
}

std::vector<geometry::Pose> sample_segment(const geometry::Pose& from, const geometry::Pose& to,
                                           int n) {
  std::vector<geometry::Pose> out;
  out.reserve(static_cast<size_t>(std::max(n, 0)));
  for (int k = 1; k <= n; ++k)
    out.push_back(k == n ? to : geometry::interpolate(from, to, static_cast<double>(k) / n));
  return out;
}

}  // namespace gptpolicy::motion
