// The constrained Cartesian controller: sample (Eq. 2), solve IK per sample (Eq. 3, 4), time with
// a progress profile, scale to joint limits, synchronize arms. Nothing is sent from here.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"
#include "gptpolicy/kinematics/ik.hpp"
#include "gptpolicy/motion/motion_settings.hpp"
#include "gptpolicy/motion/time_scaling.hpp"

namespace gptpolicy::motion {

//! One entry of a request: a target per arm slot; nullopt repeats that arm's preceding pose.
using Waypoint = std::vector<std::optional<geometry::Pose>>;

//! Why a request was refused as a whole; the IK codes mirror kinematics::IkFailure.
enum class PlanRejectionReason {
  ik_residual,
  ik_joint_limit,
  ik_unreachable,
  ik_seed_out_of_limits,
  ik_non_finite,
  invalid_request,  //!< waypoints and measured joints do not fit together
  profile,          //!< no progress profile for a segment
  joint_step,       //!< successive samples more than max_joint_step_rad apart, even bisected
  duration_limit,   //!< the reference would be longer than max_reference_duration_s
};

//! The wire name ("ik_residual", ...).
std::string_view to_string(PlanRejectionReason r);

//! Why a request was refused as a whole (nothing of it may be sent).
struct PlanRejection {
  PlanRejectionReason reason = PlanRejectionReason::invalid_request;
  std::string message;
  std::string arm;
  int segment = -1;           //!< waypoint index
  int sample = -1;            //!< sample index within the segment (1-based, as in s = k / n)
  double residual_m = 0.0;    //!< best translation residual reached at that sample
  double residual_rad = 0.0;  //!< best rotation residual reached
};

struct ArmPlan {
  std::string arm;
  bool moves = false;         //!< false: every entry null, no trajectory for this arm
  std::vector<double> times;  //!< s from motion start; times[0] = 0 is the measured start
  std::vector<Eigen::VectorXd> joints;
  std::vector<int> segment_end;                            //!< index of each segment's last sample
  std::vector<double> segment_error_m, segment_error_rad;  //!< endpoint FK error per segment
  std::vector<geometry::Pose> planned_tcp;                 //!< start and every waypoint, as planned
  int ik_samples = 0;                             //!< IK solutions (path samples) in the plan
  double time_scale = 1.0;                        //!< alpha of the time-scaling rule for this arm
  double max_error_m = 0.0, max_error_rad = 0.0;  //!< over all samples
  DerivativeRatios ratios;                        //!< measured on the final timed samples
};

struct Plan {
  bool accepted = false;
  std::optional<PlanRejection> rejection;
  std::vector<ArmPlan> arms;
  std::vector<double> segment_durations_s;  //!< common (synchronized) per segment
  double duration_s = 0.0;                  //!< motion, without start delay and hold
  double start_delay_s = 0.0;
  double final_hold_s = 0.0;
};

//! Scratch reused across plans (IK buffers).
struct PlanScratch {
  kinematics::IkScratch ik;
};

class Planner {
 public:
  //! Both are referenced, not copied: they must outlive the planner (a robot's profile does).
  Planner(const kinematics::ArmModel& model, const MotionSettings& settings)
      : model_(model), settings_(settings) {}

  //! Plans waypoints from measured joints (one per arm slot, names from arm_names).
  Plan plan(const std::vector<Waypoint>& waypoints, const std::vector<Eigen::VectorXd>& measured,
            const std::vector<std::string>& arm_names, PlanScratch& scratch) const;

  const kinematics::ArmModel& model() const { return model_; }
  const MotionSettings& settings() const { return settings_; }

 private:
  const kinematics::ArmModel& model_;
  const MotionSettings& settings_;
};

//! Finite-difference ratios of an arm's timed samples including one rest tick before and after.
DerivativeRatios checked_ratios(const ArmPlan& arm, const JointRateLimits& limits, double rate_hz);

//! Joints of a timed plan at time t, linear between samples, clamped to its ends.
Eigen::VectorXd joints_at(const ArmPlan& arm, double t);

//! The reference at the trajectory rate (linear in joints between timed samples), final hold
//! appended: what a streaming backend sends.
std::vector<Eigen::VectorXd> resample(const ArmPlan& arm, double rate_hz, double hold_s);

}  // namespace gptpolicy::motion
