#include "gptpolicy/motion/settle.hpp"

#include <algorithm>

namespace gptpolicy::motion {

std::string_view to_string(SettleMethod m) {
  switch (m) {
    case SettleMethod::span:
      return "span";
    case SettleMethod::speed:
      return "speed";
    case SettleMethod::final_hold:
      return "final_hold";
  }
  return "invalid_settle_method";
}

std::optional<SettleMethod> settle_method_from_string(std::string_view name) {
  for (auto m : {SettleMethod::span, SettleMethod::speed, SettleMethod::final_hold})
    if (to_string(m) == name) return m;
  return std::nullopt;
}

nlohmann::json SettleReport::to_json() const {
  return {{"settled", settled},
          {"timed_out", timed_out},
          {"method", to_string(method)},
          {"max_joint_residual_rad", max_joint_residual_rad},
          {"max_joint_velocity_radps", max_joint_velocity_radps},
          {"span_rad", span_rad},
          {"samples", samples},
          {"window_s", window_s},
          {"elapsed_s", elapsed_s},
          {"target_incomplete", target_incomplete}};
}

SettleDetector::SettleDetector(const SettleRules& rules, const Eigen::VectorXd& target)
    : rules_(rules), target_(target) {
  report_.method = rules.method;
}

void SettleDetector::summarize(double now) {
  report_.samples = static_cast<int>(window_.size());
  report_.window_s = window_.empty() ? 0.0 : window_.back().t - window_.front().t;
  report_.elapsed_s = now - t_first_;
  report_.max_joint_residual_rad = 0.0;
  report_.max_joint_velocity_radps = 0.0;
  report_.span_rad = 0.0;
  if (window_.empty()) return;
  Eigen::VectorXd lo = window_.front().q, hi = window_.front().q;
  for (const auto& s : window_) {
    report_.max_joint_residual_rad =
        std::max(report_.max_joint_residual_rad, (s.q - target_).cwiseAbs().maxCoeff());
    report_.max_joint_velocity_radps = std::max(report_.max_joint_velocity_radps, s.speed);
    lo = lo.cwiseMin(s.q);
    hi = hi.cwiseMax(s.q);
  }
  report_.span_rad = (hi - lo).maxCoeff();
}

bool SettleDetector::add(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  if (decided_) return true;
  if (!started_) {
    started_ = true;
    t_first_ = t;
  }
  if (!window_.empty() && t <= window_.back().t) return false;  // only distinct samples count
  const double speed = qd.size() ? qd.cwiseAbs().maxCoeff() : 0.0;
  if (rules_.method == SettleMethod::final_hold) {
    window_.push_back({t, q, speed});
    while (static_cast<int>(window_.size()) > rules_.min_samples) window_.pop_front();
    if (static_cast<int>(window_.size()) < rules_.min_samples && t - t_first_ < rules_.timeout_s)
      return false;
    summarize(t);
    const double final_error = (window_.back().q - target_).cwiseAbs().maxCoeff();
    report_.max_joint_residual_rad = final_error;  // the final sample decides
    report_.settled = final_error < rules_.position_tolerance_rad;
    report_.target_incomplete = !report_.settled && report_.span_rad < rules_.max_span_rad;
    report_.timed_out = static_cast<int>(window_.size()) < rules_.min_samples;
    decided_ = true;
    return true;
  }
  const bool within = (q - target_).cwiseAbs().maxCoeff() <= rules_.position_tolerance_rad;
  const bool slow = rules_.method != SettleMethod::speed || speed <= rules_.max_speed_radps;
  // A sample outside the tolerance (or too fast) restarts the window.
  if (!within || !slow) {
    window_.clear();
    last_rejected_ = {t, q, speed};
  } else {
    window_.push_back({t, q, speed});
  }
  if (within && slow) {
    if (rules_.method == SettleMethod::speed) {
      while (static_cast<int>(window_.size()) > rules_.min_samples) window_.pop_front();
      if (static_cast<int>(window_.size()) >= rules_.min_samples) {
        summarize(t);
        report_.settled = decided_ = true;
        return true;
      }
    } else {
      // Keep the shortest tail that still spans min_window_s with min_samples.
      while (window_.size() > 1 && static_cast<int>(window_.size()) > rules_.min_samples &&
             window_.back().t - window_[1].t >= rules_.min_window_s)
        window_.pop_front();
      const double span_t = window_.back().t - window_.front().t;
      if (static_cast<int>(window_.size()) >= rules_.min_samples && span_t >= rules_.min_window_s) {
        summarize(t);
        const bool still =
            report_.span_rad <= rules_.max_span_rad &&
            (span_t <= 0.0 || report_.span_rad / span_t <= rules_.max_span_rate_radps);
        if (still) {
          report_.settled = decided_ = true;
          return true;
        }
        window_.pop_front();  // still drifting: slide on
      }
    }
  }
  if (t - t_first_ >= rules_.timeout_s) {
    if (window_.empty()) window_.push_back(last_rejected_);  // report what kept it unsettled
    summarize(t);
    report_.timed_out = decided_ = true;
    report_.settled = false;
    return true;
  }
  return false;
}

}  // namespace gptpolicy::motion
