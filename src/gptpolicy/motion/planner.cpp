#include "gptpolicy/motion/planner.hpp"

#include <algorithm>
#include <cmath>

#include "gptpolicy/motion/path.hpp"
#include "gptpolicy/motion/profile.hpp"

namespace gptpolicy::motion {
namespace {

// Timed samples of one arm before synchronization, with per-segment start/end times.
struct ArmDraft {
  ArmPlan plan;
  std::vector<double> seg_begin, seg_end;     //!< times at segment boundaries
  std::vector<std::vector<int>> seg_samples;  //!< sample indices per segment
};

PlanRejection reject(PlanRejectionReason reason, std::string message, std::string arm = {}) {
  PlanRejection r;
  r.reason = reason;
  r.message = std::move(message);
  r.arm = std::move(arm);
  return r;
}

void scale_times(ArmPlan& a, double s) {
  for (double& t : a.times) t *= s;
}

PlanRejectionReason reason_of(kinematics::IkFailure f) {
  switch (f) {
    case kinematics::IkFailure::ik_residual:
      return PlanRejectionReason::ik_residual;
    case kinematics::IkFailure::ik_joint_limit:
      return PlanRejectionReason::ik_joint_limit;
    case kinematics::IkFailure::ik_unreachable:
      return PlanRejectionReason::ik_unreachable;
    case kinematics::IkFailure::ik_seed_out_of_limits:
      return PlanRejectionReason::ik_seed_out_of_limits;
    case kinematics::IkFailure::ik_non_finite:
      return PlanRejectionReason::ik_non_finite;
    case kinematics::IkFailure::none:
      break;
  }
  return PlanRejectionReason::ik_residual;  // not accepted without a failure: a residual
}

}  // namespace

std::string_view to_string(PlanRejectionReason r) {
  switch (r) {
    case PlanRejectionReason::ik_residual:
      return "ik_residual";
    case PlanRejectionReason::ik_joint_limit:
      return "ik_joint_limit";
    case PlanRejectionReason::ik_unreachable:
      return "ik_unreachable";
    case PlanRejectionReason::ik_seed_out_of_limits:
      return "ik_seed_out_of_limits";
    case PlanRejectionReason::ik_non_finite:
      return "ik_non_finite";
    case PlanRejectionReason::invalid_request:
      return "invalid_request";
    case PlanRejectionReason::profile:
      return "profile";
    case PlanRejectionReason::joint_step:
      return "joint_step";
    case PlanRejectionReason::duration_limit:
      return "duration_limit";
  }
  return "invalid_plan_rejection_reason";
}

DerivativeRatios checked_ratios(const ArmPlan& arm, const JointRateLimits& limits, double rate_hz) {
  if (arm.times.size() < 2) return {};
  // The reference rests one tick before the start and after the end; the tick is scaled with
  // the trajectory so that stretching time by alpha divides every ratio exactly.
  const double tick = arm.time_scale / rate_hz;
  std::vector<double> t;
  std::vector<Eigen::VectorXd> q;
  t.reserve(arm.times.size() + 2);
  q.reserve(arm.times.size() + 2);
  t.push_back(arm.times.front() - tick);
  q.push_back(arm.joints.front());
  for (size_t k = 0; k < arm.times.size(); ++k) {
    if (k > 0 && arm.times[k] <= t.back()) continue;  // holds at a shared instant
    t.push_back(arm.times[k]);
    q.push_back(arm.joints[k]);
  }
  t.push_back(arm.times.back() + tick);
  q.push_back(arm.joints.back());
  return derivative_ratios(t, q, limits);
}

Eigen::VectorXd joints_at(const ArmPlan& p, double t) {
  if (t <= p.times.front()) return p.joints.front();
  if (t >= p.times.back()) return p.joints.back();
  const auto it = std::upper_bound(p.times.begin(), p.times.end(), t);
  const size_t k = static_cast<size_t>(it - p.times.begin());
  const double t0 = p.times[k - 1], t1 = p.times[k];
  const double s = t1 > t0 ? (t - t0) / (t1 - t0) : 1.0;
  return (1.0 - s) * p.joints[k - 1] + s * p.joints[k];
}

std::vector<Eigen::VectorXd> resample(const ArmPlan& arm, double rate_hz, double hold_s) {
  std::vector<Eigen::VectorXd> out;
  if (arm.times.empty()) return out;
  const double end = arm.times.back();
  const int n = static_cast<int>(std::ceil(end * rate_hz - 1e-9));
  for (int i = 0; i <= n; ++i) out.push_back(joints_at(arm, std::min(i / rate_hz, end)));
  const int hold = static_cast<int>(std::ceil(hold_s * rate_hz - 1e-9));
  for (int i = 0; i < hold; ++i) out.push_back(arm.joints.back());
  return out;
}

Plan Planner::plan(const std::vector<Waypoint>& waypoints,
                   const std::vector<Eigen::VectorXd>& measured,
                   const std::vector<std::string>& arm_names, PlanScratch& scratch) const {
  Plan result;
  const auto& ms = settings_;
  result.start_delay_s = ms.start_delay_s;
  result.final_hold_s = ms.final_hold_s;
  const size_t arms = measured.size();
  auto fail = [&](PlanRejection r) {
    result.accepted = false;
    result.rejection = std::move(r);
    result.arms.clear();
    return result;
  };
  if (waypoints.empty()) return fail(reject(PlanRejectionReason::invalid_request, "no waypoints"));
  if (arm_names.size() != arms)
    return fail(reject(PlanRejectionReason::invalid_request,
                       "one arm name per measured joint vector is needed"));
  for (const auto& w : waypoints)
    if (w.size() != arms)
      return fail(
          reject(PlanRejectionReason::invalid_request, "every waypoint needs one entry per arm"));

  const auto& model = model_;
  std::vector<ArmDraft> drafts(arms);
  for (size_t a = 0; a < arms; ++a) {
    ArmDraft& d = drafts[a];
    ArmPlan& p = d.plan;
    p.arm = arm_names[a];
    for (const auto& w : waypoints) p.moves = p.moves || w[a].has_value();
    if (!p.moves) continue;
    const Eigen::VectorXd& q0 = measured[a];
    if (q0.size() != model.dof() || !q0.allFinite())
      return fail(reject(
          PlanRejectionReason::ik_non_finite,
          p.arm + ": measured joints must be " + std::to_string(model.dof()) + " finite numbers",
          p.arm));
    // A contact may have pushed a joint a little past its limit: IK starts from the clamped
    // joints and the first sample (the measured start) moves back inside.
    if (!model.within_limits(q0, ms.seed_limit_tolerance_rad + 1e-9))
      return fail(reject(PlanRejectionReason::ik_seed_out_of_limits,
                         p.arm + ": measured joints are more than " +
                             std::to_string(ms.seed_limit_tolerance_rad) +
                             " rad outside the joint limits; move the arm back inside its range "
                             "before planning",
                         p.arm));
    const Eigen::VectorXd seed0 = q0.cwiseMax(model.limits().lower).cwiseMin(model.limits().upper);
    geometry::Pose prev = model.fk(seed0);
    p.planned_tcp.push_back(prev);
    p.times.push_back(0.0);
    p.joints.push_back(q0);
    Eigen::VectorXd seed = seed0;
    double t = 0.0;
    for (size_t s = 0; s < waypoints.size(); ++s) {
      const geometry::Pose next = waypoints[s][a] ? *waypoints[s][a] : prev;
      const int n = segment_sample_count(prev, next, ms.sampling);
      d.seg_begin.push_back(t);
      d.seg_samples.emplace_back();
      if (n > 0) {
        const auto poses = sample_segment(prev, next, n);
        const double v = n / segment_min_duration(prev, next, ms.sampling);
        const double acc = v / ms.progress_rise_time_s;
        auto prof = ProgressProfile::rest_to_rest(n, {v, acc, acc / ms.progress_jerk_time_s});
        if (!prof) return fail(reject(PlanRejectionReason::profile, prof.error(), p.arm));
        const double bound = ms.max_joint_step_rad;
        const auto jump = [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
          return bound > 0.0 && (b - a).cwiseAbs().maxCoeff() >= bound;
        };
        for (int k = 1; k <= n; ++k) {
          auto ik = kinematics::solve_ik(model, poses[k - 1], seed, ms.ik, scratch.ik);
          if (ik.accepted && jump(seed, ik.q)) {
            // Bisect the step (2, 4, 8 sub-samples on the same path) before refusing; the
            // sub-samples are kept, timed between their neighbours.
            const geometry::Pose from = k == 1 ? prev : poses[k - 2];
            const double t_from = k == 1 ? 0.0 : prof->time_at(k - 1);
            bool bridged = false;
            for (int m = 2; m <= 8 && !bridged; m *= 2) {
              std::vector<Eigen::VectorXd> sub;
              Eigen::VectorXd s_seed = seed;
              bool ok = true;
              for (int j = 1; j <= m && ok; ++j) {
                const auto sik = kinematics::solve_ik(
                    model, j == m ? poses[k - 1] : geometry::interpolate(from, poses[k - 1],
                                                                        double(j) / m),
                    s_seed, ms.ik, scratch.ik);
                ok = sik.accepted && !jump(s_seed, sik.q);
                if (ok) sub.push_back(sik.q), s_seed = sik.q;
              }
              if (!ok) continue;
              for (int j = 1; j < m; ++j) {
                d.seg_samples.back().push_back(static_cast<int>(p.joints.size()));
                p.joints.push_back(sub[static_cast<size_t>(j - 1)]);
                p.times.push_back(t + t_from + (prof->time_at(k) - t_from) * j / m);
              }
              ik.q = sub.back();
              std::tie(ik.error_m, ik.error_rad) =
                  kinematics::pose_residual(model, ik.q, poses[k - 1]);
              bridged = true;
            }
            if (!bridged) {
              PlanRejection r = reject(
                  PlanRejectionReason::joint_step,
                  p.arm + ": the joints would jump " +
                      std::to_string((ik.q - seed).cwiseAbs().maxCoeff()) +
                      " rad between samples (bound " + std::to_string(bound) + " rad) at segment " +
                      std::to_string(s) + ", sample " + std::to_string(k) + " of " +
                      std::to_string(n) + ", even with the step bisected",
                  p.arm);
              r.segment = static_cast<int>(s);
              r.sample = k;
              return fail(std::move(r));
            }
          }
          if (!ik.accepted) {
            PlanRejection r =
                reject(reason_of(ik.failure),
                       p.arm + ": no IK solution within tolerance at segment " + std::to_string(s) +
                           ", sample " + std::to_string(k) + " of " + std::to_string(n),
                       p.arm);
            r.segment = static_cast<int>(s);
            r.sample = k;
            r.residual_m = ik.error_m;
            r.residual_rad = ik.error_rad;
            return fail(std::move(r));
          }
          seed = ik.q;
          p.max_error_m = std::max(p.max_error_m, ik.error_m);
          p.max_error_rad = std::max(p.max_error_rad, ik.error_rad);
          d.seg_samples.back().push_back(static_cast<int>(p.joints.size()));
          p.joints.push_back(ik.q);
          p.times.push_back(t + prof->time_at(k));
          if (k == n) {
            p.segment_error_m.push_back(ik.error_m);
            p.segment_error_rad.push_back(ik.error_rad);
          }
        }
        p.ik_samples += n;
        t += prof->duration();
      } else {
        p.segment_error_m.push_back(p.segment_error_m.empty() ? 0.0 : p.segment_error_m.back());
        p.segment_error_rad.push_back(p.segment_error_rad.empty() ? 0.0
                                                                  : p.segment_error_rad.back());
      }
      d.seg_end.push_back(t);
      p.planned_tcp.push_back(next);
      prev = next;
    }
    // Paper's time-scaling rule on this arm's timed samples.
    p.time_scale = stretch_factor(checked_ratios(p, ms.joint_limits, ms.sampling.rate_hz),
                                  ms.time_scale_margin);
    scale_times(p, p.time_scale);
    for (double& x : d.seg_begin) x *= p.time_scale;
    for (double& x : d.seg_end) x *= p.time_scale;
  }

  // Synchronize corresponding segments to the longest, slowing the faster arms.
  const size_t segs = waypoints.size();
  result.segment_durations_s.assign(segs, 0.0);
  for (size_t s = 0; s < segs; ++s)
    for (const auto& d : drafts)
      if (d.plan.moves)
        result.segment_durations_s[s] =
            std::max(result.segment_durations_s[s], d.seg_end[s] - d.seg_begin[s]);
  for (auto& d : drafts) {
    ArmPlan& p = d.plan;
    if (!p.moves) continue;
    std::vector<Eigen::VectorXd> joints;
    std::vector<double> new_times;
    joints.push_back(p.joints.front());
    new_times.push_back(0.0);
    double common = 0.0;
    for (size_t s = 0; s < segs; ++s) {
      const double own = d.seg_end[s] - d.seg_begin[s];
      const double target = result.segment_durations_s[s];
      const double stretch = own > 0.0 ? target / own : 1.0;
      for (int idx : d.seg_samples[s]) {
        joints.push_back(p.joints[idx]);
        new_times.push_back(common + (p.times[idx] - d.seg_begin[s]) * stretch);
      }
      if (d.seg_samples[s].empty() && target > 0.0) {
        joints.push_back(joints.back());  // this arm holds while the other moves
        new_times.push_back(common + target);
      }
      common += target;
      p.segment_end.push_back(static_cast<int>(joints.size()) - 1);
    }
    p.joints = std::move(joints);
    p.times = std::move(new_times);
  }
  result.duration_s = 0.0;
  for (double x : result.segment_durations_s) result.duration_s += x;

  // Synchronization only slows segments; re-check and stretch everything together if needed.
  double beta = 1.0;
  for (const auto& d : drafts)
    if (d.plan.moves)
      beta = std::max(beta,
                      stretch_factor(checked_ratios(d.plan, ms.joint_limits, ms.sampling.rate_hz),
                                     ms.time_scale_margin));
  if (beta > 1.0) {
    for (auto& d : drafts) {
      scale_times(d.plan, beta);
      d.plan.time_scale *= beta;
    }
    for (double& x : result.segment_durations_s) x *= beta;
    result.duration_s *= beta;
  }
  for (auto& d : drafts) {
    if (d.plan.moves) d.plan.ratios = checked_ratios(d.plan, ms.joint_limits, ms.sampling.rate_hz);
    result.arms.push_back(std::move(d.plan));
  }
  if (ms.max_reference_duration_s > 0.0 && result.duration_s > ms.max_reference_duration_s)
    return fail(reject(PlanRejectionReason::duration_limit,
                       "the reference would last " + std::to_string(result.duration_s) +
                           " s, over the " + std::to_string(ms.max_reference_duration_s) +
                           " s cap; split the motion into shorter requests"));
  result.accepted = true;
  return result;
}

}  // namespace gptpolicy::motion
