// Settling detection over measured joint samples after a reference ends (paper's settling rules).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace gptpolicy::motion {

//! How settling is decided (paper's table): encoder span over a window, or joint speed.
enum class SettleMethod {
  span,   //!< YAM
  speed,  //!< ARX
  //! Morphi Kino: the last min_samples reads of the final hold; arrived when the final error is
  //! within the tolerance; a stable miss (span under max_span_rad) is target_incomplete.
  final_hold,
};

//! "span" or "speed".
std::string_view to_string(SettleMethod m);
//! The method with that name, or nullopt.
std::optional<SettleMethod> settle_method_from_string(std::string_view name);

//! Settling rules for measured joints after the reference ends (paper's table).
struct SettleRules {
  SettleMethod method = SettleMethod::span;
  double position_tolerance_rad = 0.03;
  double min_window_s = 0.0;
  int min_samples = 10;
  double max_span_rad = 0.002;
  double max_span_rate_radps = 0.05;
  double max_speed_radps = 0.05;
  double timeout_s = 3.0;
};

struct SettleReport {
  bool settled = false;
  bool timed_out = false;
  SettleMethod method = SettleMethod::span;
  double max_joint_residual_rad = 0.0;  //!< |q - q_target| over the deciding window
  double max_joint_velocity_radps = 0.0;
  double span_rad = 0.0;  //!< max per-joint encoder span over the window
  int samples = 0;        //!< samples in the deciding window
  double window_s = 0.0;
  double elapsed_s = 0.0;  //!< from the first sample to the decision
  //! final_hold: a stable miss (off target by more than the tolerance, but still): the
  //! paper's target_incomplete, returned to the policy to assess.
  bool target_incomplete = false;

  nlohmann::json to_json() const;
};

//! Fed measured samples one by one; decides settled, or unsettled at the timeout.
//! span (YAM): window >= min_window_s and >= min_samples distinct samples, every joint within the
//! position tolerance, encoder span <= max_span_rad and span / window <= max_span_rate_radps.
//! speed (ARX): min_samples consecutive samples within tolerance and below max_speed_radps.
//! final_hold (Kino): decided at min_samples distinct samples (or the timeout): settled when the
//! last one is within tolerance, else target_incomplete when their span is under max_span_rad.
class SettleDetector {
 public:
  SettleDetector(const SettleRules& rules, const Eigen::VectorXd& target);

  //! Adds a sample; returns true once decided (settled or timed out).
  bool add(double t, const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  bool decided() const { return decided_; }
  const SettleReport& report() const { return report_; }

 private:
  struct Sample {
    double t;
    Eigen::VectorXd q;
    double speed;
  };
  SettleRules rules_;
  Eigen::VectorXd target_;
  std::deque<Sample> window_;
  Sample last_rejected_{0.0, {}, 0.0};
  double t_first_ = 0.0;
  bool started_ = false;
  bool decided_ = false;
  SettleReport report_;
  void summarize(double now);
};

}  // namespace gptpolicy::motion
