// The collision model of an embodiment (issue 16): the URDF collision geometry of every arm in
// its mounted pose plus the fixed scene of the profile, for FCL distance and collision queries.
// Immutable after building; per-query buffers live in CollisionScratch. FCL stays out of this
// header.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "gptpolicy/geometry/pose.hpp"
#include "gptpolicy/kinematics/arm_model.hpp"
#include "gptpolicy/safety/safety_settings.hpp"

namespace gptpolicy::safety {

struct CollisionGeometry;  // collision_model.cpp: the FCL shapes

//! What a body is, for reports: "left/link_3", "right/link_6", "scene/table".
struct BodyRef {
  int arm = -1;   //!< arm slot, -1 for the fixed scene
  int link = -1;  //!< index into CollisionModel::link_names() of that arm, or obstacle index
  std::string name;
};

//! The closest pair found by a query, with the distance (negative or zero: in contact).
struct Separation {
  BodyRef a, b;
  double distance_m = 0.0;
  bool valid = false;  //!< false: no pair of this kind exists (one arm, no obstacles)
  //! false: every pair of this kind was beyond the cut-off and distance_m is only a lower
  //! bound from bounding spheres (the true distance is at least this).
  bool exact = true;
};

//! The kinds of pairs a configuration is checked for.
enum class PairKind { arm_arm, arm_scene, fingertip_zone };

//! "arm_arm", "arm_scene", "fingertip_zone".
std::string_view to_string(PairKind k);

//! One pair of bodies whose exact distance was computed (within the query's cut-off).
struct PairDistance {
  PairKind kind = PairKind::arm_arm;
  BodyRef a, b;
  double distance_m = 0.0;  //!< fingertip_zone: distance plus the allowed contact depth
};

//! Buffers reused across queries (link frames, FCL requests); one per thread.
struct CollisionScratch {
  std::vector<std::vector<Eigen::Isometry3d>> link_frames;  //!< per arm, world frame
  std::shared_ptr<void> fcl;  //!< collision_model.cpp's own buffers
};

//! The closest pairs of one configuration, by kind.
struct ConfigurationSeparation {
  Separation arm_arm;    //!< between the two arms (invalid for one arm)
  Separation arm_scene;  //!< any arm link to any obstacle (fingertip-zone pairs excluded)
  Separation fingertip_zone;  //!< fingertip links to contact zones, depth already allowed for
  //! Pairs farther apart than this are not computed exactly (only known to be farther):
  //! the query's cut-off, so that far-apart links cost a bounding-sphere test.
  double cutoff_m = 0.0;
};

class CollisionModel {
 public:
  //! One arm per mount (world pose of its base), all of the same URDF chain base -> tcp.
  //! Every link of the chain with <collision> elements (sphere, cylinder, box; mesh refused
  //! with a clear error) becomes a body. Throws std::runtime_error naming the file and link.
  static CollisionModel build(const kinematics::ArmModel& model,
                              const std::filesystem::path& urdf,
                              const std::vector<std::string>& arm_names,
                              const std::vector<geometry::Pose>& mounts,
                              const SafetySettings& settings);
  ~CollisionModel();
  CollisionModel(CollisionModel&&) noexcept;
  CollisionModel& operator=(CollisionModel&&) noexcept;

  const std::vector<std::string>& arm_names() const { return arm_names_; }
  //! Chain links (base first) that carry collision geometry, same for every arm.
  const std::vector<std::string>& link_names() const { return link_names_; }
  const SafetySettings& settings() const { return settings_; }
  const kinematics::ArmModel& arm_model() const { return *model_; }

  //! Separations of one configuration (joints per arm slot, radians). Exact (FCL) for every
  //! pair whose bounding spheres are within cutoff_m; others are reported only if nothing
  //! closer exists, with their bounding-sphere lower bound.
  ConfigurationSeparation separation(const std::vector<Eigen::VectorXd>& joints,
                                     double cutoff_m, CollisionScratch& scratch) const;
  //! The same, and every pair whose exact distance is within cutoff_m appended to *within
  //! (cleared first): what the plan check needs to follow each pair, not only the closest.
  ConfigurationSeparation separation(const std::vector<Eigen::VectorXd>& joints, double cutoff_m,
                                     CollisionScratch& scratch,
                                     std::vector<PairDistance>* within) const;

  //! Only the arm-arm pairs (the run-time monitor's question), same rules as separation().
  Separation arm_arm_separation(const std::vector<Eigen::VectorXd>& joints, double cutoff_m,
                                CollisionScratch& scratch) const;

  //! World pose of each arm's base, by arm slot.
  const std::vector<geometry::Pose>& mounts() const { return mounts_; }
  //! A mobile body moved the arms' bases (issue 14): later queries use these mounts. Not
  //! thread-safe: the episode that owns the model calls it between queries. Throws
  //! std::invalid_argument for a count other than one per arm.
  void set_mounts(const std::vector<geometry::Pose>& mounts);
  //! The closest pair of the robot's own body (attached obstacles: a mobile robot's torso and
  //! head) and the fixed scene at the current mounts; invalid without attached obstacles.
  Separation body_scene_separation() const;

  //! Bodies and their world poses at a configuration, for tests and the viewer: one entry per
  //! collision shape (arm, link, shape kind, world pose, dimensions).
  nlohmann::json describe(const std::vector<Eigen::VectorXd>& joints,
                          CollisionScratch& scratch) const;

 private:
  CollisionModel() = default;
  ConfigurationSeparation query(const std::vector<Eigen::VectorXd>& joints, double cutoff_m,
                                CollisionScratch& scratch, std::vector<PairDistance>* within,
                                bool with_scene) const;
  const kinematics::ArmModel* model_ = nullptr;
  std::vector<std::string> arm_names_;
  std::vector<std::string> link_names_;
  std::vector<geometry::Pose> mounts_;
  SafetySettings settings_;
  std::unique_ptr<CollisionGeometry> geometry_;
};

}  // namespace gptpolicy::safety
