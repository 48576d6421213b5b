#include "gptpolicy/motion/path.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::motion {
namespace {

// ceil that forgives rounding just above an integer (0.08 / 0.08 * 100 is 100, not 101).
int ceil_count(double x) { return static_cast<int>(std::ceil(x - 1e-9)); }

}  // namespace

int segment_sample_count(const geometry::Pose& from, const geometry::Pose& to,
                         const SamplingLimits& l) {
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
