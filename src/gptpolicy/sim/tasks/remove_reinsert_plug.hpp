// Remove and Reinsert Plug (kind "plug", paper Case 4): a two-prong plug seated in one socket of
// a heavy power strip whose holes leave a few millimetres of clearance; success when the plug was
// pulled out during the episode and is back, fully seated, in the same socket, released.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <string>

#include "gptpolicy/sim/task.hpp"

namespace gptpolicy::sim::tasks {

//! Sizes of the strip and the plug (assets/tasks/remove_reinsert_plug.json "strip", "plug").
struct PlugGeometry {
  double strip_length = 0.17, strip_width = 0.05, strip_height = 0.03;
  double base_thickness = 0.006;
  int sockets = 3;
  double socket_spacing = 0.05;
  double hole_half = 0.004;  //!< half the side of a square prong hole
  double strip_mass = 1.5;
  Eigen::Vector4d strip_rgba{0.93, 0.93, 0.9, 1}, base_rgba{0.12, 0.12, 0.13, 1};
  Eigen::Vector3d housing_half{0.015, 0.015, 0.02};
  double prong_half = 0.002;  //!< half the side of a square prong
  double prong_length = 0.018;
  double prong_spacing = 0.019;  //!< between the prong centres, across the strip
  double plug_mass = 0.04;
  Eigen::Vector4d plug_rgba{0.15, 0.15, 0.17, 1}, prong_rgba{0.78, 0.76, 0.7, 1};

  //! Centre of socket i on the strip's top face, in the strip frame.
  Eigen::Vector3d socket_in_strip(int i) const;
};

//! The check's numbers (the task file's "thresholds").
struct PlugThresholds {
  double seated_depth = 0.002;    //!< housing at most this far above the top face
  double socket_lateral = 0.003;  //!< plug centre from the start socket's centre
  double yaw = 0.15;              //!< modulo the half-turn symmetry of two prongs
  double tilt = 0.1;
  double pulled_out_clearance = 0.003;  //!< prong tips above the top face
  double aligned_lateral = 0.002;
  double aligned_height = 0.01;
};

//! Where the plug is relative to the strip (privileged state).
struct PlugState {
  Eigen::Vector3d in_strip;  //!< plug origin (housing bottom centre) in the strip frame
  double depth_above = 0.0;  //!< housing bottom above the top face (0 when seated)
  double tip_above = 0.0;    //!< prong tips above the top face (negative: inside the holes)
  int nearest_socket = 0;
  double lateral = 0.0;    //!< from the given socket's centre, in the strip's plane
  double yaw_error = 0.0;  //!< |yaw| to the socket, modulo a half turn
  double tilt = 0.0;
};

class PlugTask : public Task {
 public:
  //! Reads "strip", "plug", "placement" and "thresholds" of spec; throws std::runtime_error
  //! naming the field.
  PlugTask(const nlohmann::json& spec, TaskInfo info);
  const PlugGeometry& geometry() const { return geometry_; }
  const PlugThresholds& thresholds() const { return thresholds_; }
  static constexpr const char* kStrip = "power_strip";
  static constexpr const char* kPlug = "plug";

  std::string objects_xml() const override;
  //! Strip at a seeded pose, the plug seated in a seeded socket, settled; installs the monitor
  //! that marks "grasped", "pulled_out" and "aligned" and keeps the start "socket".
  void reset(SimRobot& robot, std::uint32_t seed) const override;
  TaskCheck check(SimRobot& robot) const override;
  std::unique_ptr<Oracle> make_oracle(SimRobot& robot) const override;

  //! The plug relative to the strip and to socket (its nearest when socket < 0).
  PlugState state(const SimRobot& robot, int socket = -1) const;
  //! The plug seated in socket, for resets and tests (turned by a half turn when flipped).
  void seat_plug(SimRobot& robot, int socket, bool flipped = false) const;
  //! World pose of the strip frame.
  geometry::Pose strip_pose(const SimRobot& robot) const;

 private:
  PlugGeometry geometry_;
  PlugThresholds thresholds_;
  std::array<double, 2> x_range_{}, y_range_{}, yaw_range_{};
};

//! The scripted oracle: grasp the plug with the arm on its side, pull it straight out, align it
//! over the same socket from the measured plug pose, push it in, release, withdraw; retries the
//! insertion when the check says it is not seated.
class PlugOracle : public Oracle {
 public:
  PlugOracle(const PlugTask& task, SimRobot& robot);
  std::string next_reply() override;

 private:
  enum class Phase {
    approach,
    open,
    descend,
    close,
    pull,
    align,
    insert,
    release,
    retreat,
    verify
  };
  const PlugTask& task_;
  SimRobot& robot_;
  int arm_ = 0;
  int socket_ = 0;
  Phase phase_ = Phase::approach;
  int attempts_ = 0, align_tries_ = 0, grasp_tries_ = 0;
  int yaw_choice_ = 0;  //!< which of the four grasp yaws (after refused approaches)
  bool entry_ = false;  //!< aligning at the entry height (else at the first hover)
  Eigen::Vector3d target_ = Eigen::Vector3d::Zero();  //!< last commanded TCP position (base)
  double yaw_ = 0.0;                                  //!< last commanded tool yaw

  Eigen::Vector3d to_base(const Eigen::Vector3d& world) const;
  double plug_yaw() const;
  std::string move(const std::vector<Eigen::Vector4d>& poses, const std::string& note);
  std::string gripper(double opening, const std::string& note) const;
  std::string finish(bool success) const;
};

//! The "plug" kind's factory (task_kinds()).
std::unique_ptr<Task> make_plug_task(const nlohmann::json& spec, TaskInfo info);

}  // namespace gptpolicy::sim::tasks
