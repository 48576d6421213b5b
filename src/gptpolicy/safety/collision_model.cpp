#include "gptpolicy/safety/collision_model.hpp"

#include <fcl/fcl.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <optional>
#include <stdexcept>

namespace gptpolicy::safety {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

enum class ShapeKind { sphere, cylinder, box };

const char* shape_name(ShapeKind k) {
  switch (k) {
    case ShapeKind::sphere:
      return "sphere";
    case ShapeKind::cylinder:
      return "cylinder";
    case ShapeKind::box:
      return "box";
  }
  return "?";
}

// One primitive: its FCL geometry, its pose in the owning frame and a bounding sphere radius
// around that pose's origin (every primitive is centred on its origin).
struct Shape {
  ShapeKind kind = ShapeKind::sphere;
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Isometry3d local = Eigen::Isometry3d::Identity();
  double radius_m = 0.0, length_m = 0.0;
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
  double bound_m = 0.0;  //!< bounding sphere radius
};

Shape make_shape(ShapeKind kind, const Eigen::Isometry3d& local, double radius, double length,
                 const Eigen::Vector3d& half) {
  Shape s;
  s.kind = kind;
  s.local = local;
  s.radius_m = radius;
  s.length_m = length;
  s.half_extents = half;
  switch (kind) {
    case ShapeKind::sphere:
      s.geometry = std::make_shared<fcl::Sphered>(radius);
      s.bound_m = radius;
      break;
    case ShapeKind::cylinder:
      s.geometry = std::make_shared<fcl::Cylinderd>(radius, length);
      s.bound_m = std::hypot(radius, 0.5 * length);
      break;
    case ShapeKind::box:
      s.geometry = std::make_shared<fcl::Boxd>(2.0 * half.x(), 2.0 * half.y(), 2.0 * half.z());
      s.bound_m = half.norm();
      break;
  }
  return s;
}

// A link of the chain with collision geometry: its shapes and a bounding sphere in its frame.
struct LinkBody {
  int chain_index = 0;  //!< index into ArmModel::link_names()
  std::string name;
  std::vector<Shape> shapes;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  //!< bounding sphere, link frame
  double bound_m = 0.0;
  bool fingertip = false, mounted = false;
};

struct ObstacleBody {
  std::string name;
  Shape shape;  //!< local = world pose
  Eigen::Isometry3d world_to_local = Eigen::Isometry3d::Identity();
  bool contact_zone = false;
  std::optional<Eigen::Isometry3d> attached;  //!< pose relative to arm slot 0's base
};

// Lower bound of the distance from a point to an obstacle's surface (0 inside): cheap pruning
// against large bodies such as the table, where a bounding sphere would prune nothing.
double point_distance(const ObstacleBody& o, const Eigen::Vector3d& world_point) {
  const Eigen::Vector3d p = o.world_to_local * world_point;
  switch (o.shape.kind) {
    case ShapeKind::sphere:
      return std::max(0.0, p.norm() - o.shape.radius_m);
    case ShapeKind::cylinder: {
      const double radial = std::max(0.0, std::hypot(p.x(), p.y()) - o.shape.radius_m);
      const double axial = std::max(0.0, std::abs(p.z()) - 0.5 * o.shape.length_m);
      return std::hypot(radial, axial);
    }
    case ShapeKind::box:
      return (p.cwiseAbs() - o.shape.half_extents).cwiseMax(0.0).norm();
  }
  return 0.0;
}

// A tighter lower bound for a cylinder against a box than its bounding sphere: when both ends
// of its axis lie beyond the same face of the box and within that face's extent, the distance
// to the box along that face is linear on the axis, so its smaller end value minus the radius
// bounds the cylinder from below (exact for the capsule around it). -inf when it does not apply.
double cylinder_box_bound(const ObstacleBody& o, const Eigen::Vector3d& a_world,
                          const Eigen::Vector3d& b_world, double radius) {
  const Eigen::Vector3d a = o.world_to_local * a_world, b = o.world_to_local * b_world;
  const Eigen::Vector3d& h = o.shape.half_extents;
  for (int k = 0; k < 3; ++k) {
    const int i = (k + 1) % 3, j = (k + 2) % 3;
    if (std::abs(a[i]) > h[i] || std::abs(a[j]) > h[j] || std::abs(b[i]) > h[i] ||
        std::abs(b[j]) > h[j])
      continue;
    if (a[k] > h[k] && b[k] > h[k]) return std::min(a[k], b[k]) - h[k] - radius;
    if (a[k] < -h[k] && b[k] < -h[k]) return -h[k] - std::max(a[k], b[k]) - radius;
  }
  return -kInf;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(p.position.x, p.position.y, p.position.z);
  t.linear() = Eigen::Quaterniond(p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return t;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("collision model: cannot read " + path.string());
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Per-call buffers: world centres of the shapes (computed only for links that pass the
// bounding-sphere test), link bounding spheres, the FCL requests.
struct FclScratch {
  std::vector<std::vector<Eigen::Vector3d>> shape_centre;  //!< per arm, flattened shapes
  std::vector<std::vector<char>> shapes_ready;             //!< per arm, per body: centres set
  std::vector<std::vector<Eigen::Vector3d>> link_centre;   //!< per arm, per body
  std::vector<Eigen::Isometry3d> chain;                    //!< base-frame link frames
  fcl::DistanceRequestd request;
  fcl::CollisionRequestd contact_request{1, true};  //!< one contact, with its depth
  FclScratch() {
    request.enable_signed_distance = false;
    request.enable_nearest_points = false;
    request.gjk_solver_type = fcl::GST_LIBCCD;
    contact_request.gjk_solver_type = fcl::GST_LIBCCD;
  }
};

// The closest so far of one kind: value, exactness and the pair (indices, names built once).
struct Closest {
  double distance = kInf;
  bool exact = true;
  int arm_a = -1, link_a = -1, arm_b = -1, link_b = -1;  //!< arm_b -1: obstacle link_b
  bool found = false;
  void offer(double d, bool is_exact, int aa, int la, int ab, int lb) {
    found = true;
    if (d < distance || (d == distance && is_exact && !exact)) {
      distance = d;
      exact = is_exact;
      arm_a = aa;
      link_a = la;
      arm_b = ab;
      link_b = lb;
    }
  }
};

}  // namespace

struct CollisionGeometry {
  std::vector<LinkBody> links;
  std::vector<int> shape_offset;  //!< first flattened shape index of each body
  int shape_count = 0;
  std::vector<ObstacleBody> obstacles;
  std::vector<Eigen::Isometry3d> mounts;
};

std::string_view to_string(PairKind k) {
  switch (k) {
    case PairKind::arm_arm:
      return "arm_arm";
    case PairKind::arm_scene:
      return "arm_scene";
    case PairKind::fingertip_zone:
      return "fingertip_zone";
  }
  return "?";
}

CollisionModel::~CollisionModel() = default;
CollisionModel::CollisionModel(CollisionModel&&) noexcept = default;
CollisionModel& CollisionModel::operator=(CollisionModel&&) noexcept = default;

Separation CollisionModel::body_scene_separation() const {
  Separation best;
  FclScratch fs;
  for (size_t i = 0; i < geometry_->obstacles.size(); ++i) {
    const auto& a = geometry_->obstacles[i];
    if (!a.attached) continue;
    for (size_t j = 0; j < geometry_->obstacles.size(); ++j) {
      const auto& b = geometry_->obstacles[j];
      if (b.attached) continue;
      fcl::DistanceResultd r;
      fcl::distance(a.shape.geometry.get(), a.shape.local, b.shape.geometry.get(), b.shape.local,
                    fs.request, r);
      double d = r.min_distance;
      if (d <= 0.0) {
        fcl::CollisionResultd c;
        fcl::collide(a.shape.geometry.get(), a.shape.local, b.shape.geometry.get(), b.shape.local,
                     fs.contact_request, c);
        d = c.isCollision() && c.numContacts() > 0
                ? -std::max(0.0, c.getContact(0).penetration_depth)
                : 0.0;
      }
      if (!best.valid || d < best.distance_m) {
        best.valid = true;
        best.distance_m = d;
        best.a = {-1, static_cast<int>(i), "body/" + a.name};
        best.b = {-1, static_cast<int>(j), "scene/" + b.name};
      }
    }
  }
  return best;
}

void CollisionModel::set_mounts(const std::vector<geometry::Pose>& mounts) {
  if (mounts.size() != mounts_.size())
    throw std::invalid_argument("collision model: need one mount per arm (got " +
                                std::to_string(mounts.size()) + ")");
  mounts_ = mounts;
  for (size_t i = 0; i < mounts.size(); ++i) geometry_->mounts[i] = mounts[i].isometry();
  // The robot's own body moves with the arms' bases.
  for (auto& o : geometry_->obstacles)
    if (o.attached) {
      o.shape.local = geometry_->mounts.front() * *o.attached;
      o.world_to_local = o.shape.local.inverse();
    }
}

CollisionModel CollisionModel::build(const kinematics::ArmModel& model,
                                     const std::filesystem::path& urdf_path,
                                     const std::vector<std::string>& arm_names,
                                     const std::vector<geometry::Pose>& mounts,
                                     const SafetySettings& settings) {
  const std::string origin = "collision model: " + urdf_path.string();
  if (arm_names.size() != mounts.size() || arm_names.empty())
    throw std::runtime_error(origin + ": need one mount per arm (got " +
                             std::to_string(arm_names.size()) + " names, " +
                             std::to_string(mounts.size()) + " mounts)");
  const auto urdf = urdf::parseURDF(read_file(urdf_path));
  if (!urdf) throw std::runtime_error(origin + " is not valid URDF");

  const auto& chain = model.link_names();
  const std::set<std::string> chain_set(chain.begin(), chain.end());
  for (const auto* list : {&settings.fingertip_links, &settings.mounted_links})
    for (const auto& name : *list)
      if (!chain_set.count(name))
        throw std::runtime_error(origin + ": safety link \"" + name +
                                 "\" is not a link of the chain " + chain.front() + " -> " +
                                 chain.back());

  CollisionModel out;
  out.model_ = &model;
  out.arm_names_ = arm_names;
  out.mounts_ = mounts;
  out.settings_ = settings;
  out.geometry_ = std::make_unique<CollisionGeometry>();
  auto& g = *out.geometry_;
  for (const auto& m : mounts) g.mounts.push_back(m.isometry());

  for (size_t i = 0; i < chain.size(); ++i) {
    const auto link = urdf->getLink(chain[i]);
    if (!link) throw std::runtime_error(origin + ": link \"" + chain[i] + "\" not found");
    std::vector<urdf::CollisionSharedPtr> elements = link->collision_array;
    if (elements.empty() && link->collision) elements.push_back(link->collision);
    if (elements.empty()) continue;  // no geometry: not a body
    LinkBody body;
    body.chain_index = static_cast<int>(i);
    body.name = chain[i];
    for (const auto& c : elements) {
      if (!c || !c->geometry) continue;
      const Eigen::Isometry3d local = to_isometry(c->origin);
      switch (c->geometry->type) {
        case urdf::Geometry::SPHERE: {
          const auto& s = static_cast<const urdf::Sphere&>(*c->geometry);
          if (!(s.radius > 0.0))
            throw std::runtime_error(origin + ": link \"" + chain[i] +
                                     "\": sphere radius must be positive");
          body.shapes.push_back(
              make_shape(ShapeKind::sphere, local, s.radius, 0.0, Eigen::Vector3d::Zero()));
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& s = static_cast<const urdf::Cylinder&>(*c->geometry);
          if (!(s.radius > 0.0) || !(s.length > 0.0))
            throw std::runtime_error(origin + ": link \"" + chain[i] +
                                     "\": cylinder radius and length must be positive");
          body.shapes.push_back(
              make_shape(ShapeKind::cylinder, local, s.radius, s.length, Eigen::Vector3d::Zero()));
          break;
        }
        case urdf::Geometry::BOX: {
          const auto& s = static_cast<const urdf::Box&>(*c->geometry);
          const Eigen::Vector3d half(0.5 * s.dim.x, 0.5 * s.dim.y, 0.5 * s.dim.z);
          if (!(half.minCoeff() > 0.0))
            throw std::runtime_error(origin + ": link \"" + chain[i] +
                                     "\": box size must be positive");
          body.shapes.push_back(make_shape(ShapeKind::box, local, 0.0, 0.0, half));
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& s = static_cast<const urdf::Mesh&>(*c->geometry);
          throw std::runtime_error(origin + ": link \"" + chain[i] +
                                   "\": mesh collision geometry (" + s.filename +
                                   ") is not supported; approximate it with spheres, cylinders "
                                   "or boxes");
        }
      }
    }
    if (body.shapes.empty()) continue;
    // Bounding sphere: centre of the shapes' bounds box, radius covering every shape's sphere.
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(kInf), hi = Eigen::Vector3d::Constant(-kInf);
    for (const auto& s : body.shapes) {
      lo = lo.cwiseMin(s.local.translation() - Eigen::Vector3d::Constant(s.bound_m));
      hi = hi.cwiseMax(s.local.translation() + Eigen::Vector3d::Constant(s.bound_m));
    }
    body.centre = 0.5 * (lo + hi);
    for (const auto& s : body.shapes)
      body.bound_m =
          std::max(body.bound_m, (s.local.translation() - body.centre).norm() + s.bound_m);
    body.fingertip =
        std::count(settings.fingertip_links.begin(), settings.fingertip_links.end(), body.name) > 0;
    body.mounted =
        std::count(settings.mounted_links.begin(), settings.mounted_links.end(), body.name) > 0;
    g.shape_offset.push_back(g.shape_count);
    g.shape_count += static_cast<int>(body.shapes.size());
    out.link_names_.push_back(body.name);
    g.links.push_back(std::move(body));
  }
  if (g.links.empty())
    throw std::runtime_error(origin + ": no link of the chain " + chain.front() + " -> " +
                             chain.back() + " has collision geometry");

  for (const auto& o : settings.obstacles) {
    ObstacleBody b;
    b.name = o.name;
    b.contact_zone = o.contact_zone;
    const ShapeKind kind = o.shape == Obstacle::Shape::box      ? ShapeKind::box
                           : o.shape == Obstacle::Shape::sphere ? ShapeKind::sphere
                                                                : ShapeKind::cylinder;
    const Eigen::Isometry3d pose =
        o.attached ? mounts.front().isometry() * o.attached->isometry() : o.pose.isometry();
    b.shape = make_shape(kind, pose, o.radius_m, o.length_m, o.half_extents);
    b.world_to_local = b.shape.local.inverse();
    if (o.attached) b.attached = o.attached->isometry();
    g.obstacles.push_back(std::move(b));
  }
  return out;
}

ConfigurationSeparation CollisionModel::separation(const std::vector<Eigen::VectorXd>& joints,
                                                   double cutoff_m,
                                                   CollisionScratch& scratch) const {
  return separation(joints, cutoff_m, scratch, nullptr);
}

ConfigurationSeparation CollisionModel::separation(const std::vector<Eigen::VectorXd>& joints,
                                                   double cutoff_m, CollisionScratch& scratch,
                                                   std::vector<PairDistance>* within) const {
  return query(joints, cutoff_m, scratch, within, true);
}

Separation CollisionModel::arm_arm_separation(const std::vector<Eigen::VectorXd>& joints,
                                              double cutoff_m, CollisionScratch& scratch) const {
  return query(joints, cutoff_m, scratch, nullptr, false).arm_arm;
}

ConfigurationSeparation CollisionModel::query(const std::vector<Eigen::VectorXd>& joints,
                                              double cutoff_m, CollisionScratch& scratch,
                                              std::vector<PairDistance>* within,
                                              bool with_scene) const {
  const auto& g = *geometry_;
  const size_t arms = arm_names_.size();
  if (joints.size() != arms)
    throw std::invalid_argument("collision model: " + std::to_string(joints.size()) +
                                " joint vectors for " + std::to_string(arms) + " arms");
  for (const auto& q : joints)
    if (q.size() != model_->dof())
      throw std::invalid_argument("collision model: joint vector of size " +
                                  std::to_string(q.size()) + ", the arm has " +
                                  std::to_string(model_->dof()));
  if (!scratch.fcl) scratch.fcl = std::make_shared<FclScratch>();
  auto& fs = *static_cast<FclScratch*>(scratch.fcl.get());
  if (within) within->clear();

  // World frames of every link and link bounding sphere; shape centres on demand.
  scratch.link_frames.resize(arms);
  fs.shape_centre.resize(arms);
  fs.shapes_ready.resize(arms);
  fs.link_centre.resize(arms);
  for (size_t a = 0; a < arms; ++a) {
    model_->link_frames(joints[a], fs.chain);
    auto& frames = scratch.link_frames[a];
    frames.resize(fs.chain.size());
    for (size_t i = 0; i < fs.chain.size(); ++i) frames[i] = g.mounts[a] * fs.chain[i];
    fs.shape_centre[a].resize(g.shape_count);
    fs.shapes_ready[a].assign(g.links.size(), 0);
    fs.link_centre[a].resize(g.links.size());
    for (size_t b = 0; b < g.links.size(); ++b)
      fs.link_centre[a][b] = frames[g.links[b].chain_index] * g.links[b].centre;
  }
  // The shapes of a link that passed the link-level test: world centres once per call.
  auto centres = [&](size_t a, size_t b) -> const Eigen::Vector3d* {
    Eigen::Vector3d* out = fs.shape_centre[a].data() + g.shape_offset[b];
    if (!fs.shapes_ready[a][b]) {
      const auto& f = scratch.link_frames[a][g.links[b].chain_index];
      for (size_t s = 0; s < g.links[b].shapes.size(); ++s)
        out[s] = f * g.links[b].shapes[s].local.translation();
      fs.shapes_ready[a][b] = 1;
    }
    return out;
  };
  auto shape_world = [&](size_t a, size_t b, size_t s) {
    return scratch.link_frames[a][g.links[b].chain_index] * g.links[b].shapes[s].local;
  };

  // Separated: GJK distance. Overlapping: minus the EPA penetration depth of a collide query
  // (FCL 0.7's signed distance can loop forever on coincident shapes, so it is not used).
  auto fcl_distance = [&](const Shape& sa, const Eigen::Isometry3d& ta, const Shape& sb,
                          const Eigen::Isometry3d& tb) {
    fcl::DistanceResultd r;
    fcl::distance(sa.geometry.get(), ta, sb.geometry.get(), tb, fs.request, r);
    if (r.min_distance > 0.0) return r.min_distance;
    fcl::CollisionResultd c;
    fcl::collide(sa.geometry.get(), ta, sb.geometry.get(), tb, fs.contact_request, c);
    if (!c.isCollision()) return 0.0;  // touching within GJK's tolerance
    return c.numContacts() > 0 ? -std::max(0.0, c.getContact(0).penetration_depth) : 0.0;
  };

  Closest closest[3];
  auto report = [&](PairKind kind, double d, bool exact, int aa, int la, int ab, int lb) {
    closest[static_cast<int>(kind)].offer(d, exact, aa, la, ab, lb);
    if (within && exact && d <= cutoff_m) {
      PairDistance p;
      p.kind = kind;
      p.a = {aa, la, arm_names_[aa] + "/" + g.links[la].name};
      p.b = ab >= 0 ? BodyRef{ab, lb, arm_names_[ab] + "/" + g.links[lb].name}
                    : BodyRef{-1, lb, "scene/" + g.obstacles[lb].name};
      p.distance_m = d;
      within->push_back(std::move(p));
    }
  };

  // Arm against arm: every link pair of different arms.
  for (size_t a = 0; a < arms; ++a)
    for (size_t b = a + 1; b < arms; ++b)
      for (size_t la = 0; la < g.links.size(); ++la)
        for (size_t lb = 0; lb < g.links.size(); ++lb) {
          const auto& A = g.links[la];
          const auto& B = g.links[lb];
          const double link_lb =
              (fs.link_centre[a][la] - fs.link_centre[b][lb]).norm() - A.bound_m - B.bound_m;
          if (link_lb > cutoff_m) {
            report(PairKind::arm_arm, link_lb, false, a, la, b, lb);
            continue;
          }
          double best = kInf, bound = kInf;
          const Eigen::Vector3d* ca = centres(a, la);
          const Eigen::Vector3d* cb = centres(b, lb);
          for (size_t sa = 0; sa < A.shapes.size(); ++sa) {
            for (size_t sb = 0; sb < B.shapes.size(); ++sb) {
              const double shape_lb =
                  (ca[sa] - cb[sb]).norm() - A.shapes[sa].bound_m - B.shapes[sb].bound_m;
              if (shape_lb > cutoff_m && shape_lb >= best) {
                bound = std::min(bound, shape_lb);
                continue;
              }
              best = std::min(best, fcl_distance(A.shapes[sa], shape_world(a, la, sa), B.shapes[sb],
                                                 shape_world(b, lb, sb)));
            }
          }
          report(PairKind::arm_arm, std::min(best, bound), best <= bound, a, la, b, lb);
        }

  // Arms against the scene; fingertips against contact zones are their own kind.
  const double depth = settings_.fingertip_contact_depth_m;
  for (size_t a = 0; a < arms && with_scene; ++a)
    for (size_t la = 0; la < g.links.size(); ++la) {
      const auto& A = g.links[la];
      for (size_t o = 0; o < g.obstacles.size(); ++o) {
        const auto& O = g.obstacles[o];
        if (O.contact_zone && A.mounted) continue;  // the base sits on the table
        const bool zone = O.contact_zone && A.fingertip;
        const PairKind kind = zone ? PairKind::fingertip_zone : PairKind::arm_scene;
        const double allow = zone ? depth : 0.0;
        const double link_lb = point_distance(O, fs.link_centre[a][la]) - A.bound_m + allow;
        if (link_lb > cutoff_m) {
          report(kind, link_lb, false, a, la, -1, o);
          continue;
        }
        double best = kInf, bound = kInf;
        const Eigen::Vector3d* ca = centres(a, la);
        for (size_t sa = 0; sa < A.shapes.size(); ++sa) {
          const Shape& sh = A.shapes[sa];
          double shape_lb = point_distance(O, ca[sa]) - sh.bound_m + allow;
          if (shape_lb <= cutoff_m && sh.kind == ShapeKind::cylinder &&
              O.shape.kind == ShapeKind::box) {
            const Eigen::Vector3d axis = scratch.link_frames[a][A.chain_index].linear() *
                                         (sh.local.linear().col(2) * (0.5 * sh.length_m));
            shape_lb = std::max(
                shape_lb, cylinder_box_bound(O, ca[sa] - axis, ca[sa] + axis, sh.radius_m) + allow);
          }
          if (shape_lb > cutoff_m && shape_lb >= best) {
            bound = std::min(bound, shape_lb);
            continue;
          }
          best = std::min(
              best,
              fcl_distance(A.shapes[sa], shape_world(a, la, sa), O.shape, O.shape.local) + allow);
        }
        report(kind, std::min(best, bound), best <= bound, a, la, -1, o);
      }
    }

  ConfigurationSeparation out;
  out.cutoff_m = cutoff_m;
  Separation* slots[3] = {&out.arm_arm, &out.arm_scene, &out.fingertip_zone};
  for (int k = 0; k < 3; ++k) {
    const auto& c = closest[k];
    if (!c.found) continue;
    auto& s = *slots[k];
    s.valid = true;
    s.exact = c.exact;
    s.distance_m = c.distance;
    s.a = {c.arm_a, c.link_a, arm_names_[c.arm_a] + "/" + g.links[c.link_a].name};
    s.b = c.arm_b >= 0
              ? BodyRef{c.arm_b, c.link_b, arm_names_[c.arm_b] + "/" + g.links[c.link_b].name}
              : BodyRef{-1, c.link_b, "scene/" + g.obstacles[c.link_b].name};
  }
  return out;
}

nlohmann::json CollisionModel::describe(const std::vector<Eigen::VectorXd>& joints,
                                        CollisionScratch& scratch) const {
  const auto& g = *geometry_;
  separation(joints, 0.0, scratch);  // fills the world frames
  auto entry = [](const std::string& arm, const std::string& body, const Shape& s,
                  const Eigen::Isometry3d& world) {
    geometry::Pose p;
    p.position = world.translation();
    p.orientation = Eigen::Quaterniond(world.linear()).normalized();
    nlohmann::json e = {{"arm", arm},
                        {"body", body},
                        {"shape", shape_name(s.kind)},
                        {"pose_xyzquat", geometry::to_xyzquat(p)}};
    if (s.kind == ShapeKind::box) {
      e["half_extents"] = {s.half_extents.x(), s.half_extents.y(), s.half_extents.z()};
    } else {
      e["radius_m"] = s.radius_m;
      if (s.kind == ShapeKind::cylinder) e["length_m"] = s.length_m;
    }
    return e;
  };
  nlohmann::json out = nlohmann::json::array();
  for (size_t a = 0; a < arm_names_.size(); ++a)
    for (size_t b = 0; b < g.links.size(); ++b)
      for (size_t s = 0; s < g.links[b].shapes.size(); ++s) {
        auto e = entry(arm_names_[a], arm_names_[a] + "/" + g.links[b].name, g.links[b].shapes[s],
                       scratch.link_frames[a][g.links[b].chain_index] * g.links[b].shapes[s].local);
        e["link"] = g.links[b].name;
        out.push_back(std::move(e));
      }
  for (const auto& o : g.obstacles) {
    auto e = entry("scene", "scene/" + o.name, o.shape, o.shape.local);
    e["contact_zone"] = o.contact_zone;
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace gptpolicy::safety
