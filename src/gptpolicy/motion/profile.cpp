#include "gptpolicy/motion/profile.hpp"

#include <algorithm>
#include <cmath>

namespace gptpolicy::motion {

Expected<ProgressProfile, std::string> ProgressProfile::rest_to_rest(double distance,
                                                                     const ProfileLimits& lim) {
  const double v = lim.max_velocity, a = lim.max_acceleration, j = lim.max_jerk;
  if (!std::isfinite(distance) || !std::isfinite(v) || !std::isfinite(a) || !std::isfinite(j))
    return unexpected(std::string("profile: distance and limits must be finite"));
  if (!(v > 0.0) || !(a > 0.0) || !(j > 0.0))
    return unexpected(std::string("profile: velocity, acceleration and jerk limits must be > 0"));
  ProgressProfile p;
  p.distance_ = distance;
  p.sign_ = distance < 0.0 ? -1.0 : 1.0;
  const double d = std::abs(distance);
  if (d > 0.0) {
    // Accelerating from rest to peak velocity vp: jerk time tj and constant-acceleration time tc.
    auto ramp = [&](double vp, double& tj, double& tc) {
      if (vp * j >= a * a) {
        tj = a / j;
        tc = std::max(0.0, vp / a - a / j);
      } else {
        tj = std::sqrt(vp / j);
        tc = 0.0;
      }
    };
    double tj = 0.0, tc = 0.0, tv = 0.0;
    ramp(v, tj, tc);
    const double d_at_v = v * (2.0 * tj + tc);  // accelerate to v and back to rest
    if (d_at_v <= d) {
      tv = (d - d_at_v) / v;
    } else if (d >= 2.0 * a * a * a / (j * j)) {
      // Acceleration limit reached, velocity limit not: d = vp (vp / a + a / j).
      const double b = a * a / j;
      const double vp = 0.5 * (-b + std::sqrt(b * b + 4.0 * a * d));
      tj = a / j;
      tc = std::max(0.0, vp / a - a / j);
    } else {
      // Neither limit reached: d = 2 vp^(3/2) / sqrt(j).
      const double vp = std::cbrt(d * d * j / 4.0);
      tj = std::sqrt(vp / j);
      tc = 0.0;
    }
    p.durations_ = {tj, tc, tj, tv, tj, tc, tj};
    p.jerks_ = {j, 0.0, -j, 0.0, -j, 0.0, j};
  }
  for (int i = 0; i < 7; ++i) {
    p.start_time_[i + 1] = p.start_time_[i] + p.durations_[i];
    p.start_[i + 1] = p.evaluate(i, p.durations_[i]);
  }
  return p;
}

ProfileState ProgressProfile::evaluate(int i, double t) const {
  const ProfileState& s = start_[i];
  const double jk = jerks_[i];
  ProfileState out;
  out.position = s.position + t * (s.velocity + t * (s.acceleration / 2.0 + t * jk / 6.0));
  out.velocity = s.velocity + t * (s.acceleration + t * jk / 2.0);
  out.acceleration = s.acceleration + t * jk;
  out.jerk = jk;
  return out;
}

ProfileState ProgressProfile::at(double t) const {
  ProfileState s;
  if (t >= duration()) {
    s.position = distance_;
    return s;
  }
  if (t > 0.0) {
    int i = 0;
    while (i < 6 && t >= start_time_[i + 1]) ++i;
    s = evaluate(i, t - start_time_[i]);
  }
  s.position = s.position * sign_ + 0.0;  // + 0.0 turns -0 into 0
  s.velocity = s.velocity * sign_ + 0.0;
  s.acceleration = s.acceleration * sign_ + 0.0;
  s.jerk = s.jerk * sign_ + 0.0;
  return s;
}

double ProgressProfile::time_at(double x) const {
  const double d = std::abs(distance_);
  const double target = std::clamp(x * sign_, 0.0, d);
  if (target <= 0.0) return 0.0;
  if (target >= d) return duration();
  int i = 0;
  while (i < 6 && target >= start_[i + 1].position) ++i;
  // Position is monotone within a phase: Newton steps kept inside a shrinking bracket.
  double lo = 0.0, hi = durations_[i], t = 0.5 * hi;
  for (int it = 0; it < 100 && hi - lo > 1e-15 * std::max(1.0, duration()); ++it) {
    const ProfileState s = evaluate(i, t);
    const double f = s.position - target;
    if (f > 0.0) hi = t;
    else lo = t;
    double next = s.velocity > 0.0 ? t - f / s.velocity : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (std::abs(next - t) < 1e-16) break;
    t = next;
  }
  return start_time_[i] + t;
}

}  // namespace gptpolicy::motion
