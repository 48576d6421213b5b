#include "gptpolicy/kinematics/arm_model.hpp"

#include <urdf_parser/urdf_parser.h>

#include <fstream>
#include <sstream>
#include <stdexcept>

#include <kdl/chain.hpp>

#include "gptpolicy/kinematics/kdl_chain.hpp"

namespace gptpolicy::kinematics {
namespace {

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()(r) = f.p(r);
  }
  return t;
}

KDL::Joint to_kdl(const urdf::Joint& j, const KDL::Frame& origin) {
  const KDL::Vector axis = origin.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z);
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, origin.p, axis, KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::None);  // fixed; floating and planar as kdl_parser
  }
}

// The segments from base to tip as kdl_parser builds them, read from the URDF model directly:
// kdl_parser would load ROS's logging, Boost and Python at every start-up of the binary.
bool chain_from_urdf(const urdf::ModelInterface& model, const std::string& base,
                     const std::string& tip, KDL::Chain& chain) {
  std::vector<urdf::JointConstSharedPtr> joints;  // tip first
  urdf::LinkConstSharedPtr link = model.getLink(tip);
  while (link && link->name != base) {
    if (!link->parent_joint) return false;
    joints.push_back(link->parent_joint);
    link = model.getLink(link->parent_joint->parent_link_name);
  }
  if (!link) return false;
  for (auto it = joints.rbegin(); it != joints.rend(); ++it) {
    const urdf::Pose& o = (*it)->parent_to_joint_origin_transform;
    const KDL::Frame origin(
        KDL::Rotation::Quaternion(o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w),
        KDL::Vector(o.position.x, o.position.y, o.position.z));
    chain.addSegment(KDL::Segment((*it)->child_link_name, to_kdl(**it, origin), origin));
  }
  return true;
}

}  // namespace

ArmModel ArmModel::from_urdf_file(const std::filesystem::path& path, const std::string& base_link,
                                  const std::string& tip_link) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("robot model: cannot open " + path.string());
  std::stringstream ss;
  ss << in.rdbuf();
  return from_urdf_string(ss.str(), base_link, tip_link, path.string());
}

ArmModel ArmModel::from_urdf_string(const std::string& xml, const std::string& base_link,
                                    const std::string& tip_link, const std::string& origin) {
  const auto urdf = urdf::parseURDF(xml);
  if (!urdf) throw std::runtime_error("robot model: " + origin + " is not valid URDF");
  ArmModel m;
  auto kdl = std::make_shared<KdlChain>();
  if (!chain_from_urdf(*urdf, base_link, tip_link, kdl->chain))
    throw std::runtime_error("robot model: " + origin + " has no chain from \"" + base_link +
                             "\" to \"" + tip_link + "\"");
  std::vector<double> lo, hi, vel, eff;
  m.kdl_ = kdl;
  m.link_names_.push_back(base_link);
  for (const auto& seg : kdl->chain.segments) {
    m.link_names_.push_back(seg.getName());
    const KDL::Joint& j = seg.getJoint();
    Step step;
    step.tip = to_eigen(seg.getFrameToTip());
    step.origin = Eigen::Vector3d(j.JointOrigin().x(), j.JointOrigin().y(), j.JointOrigin().z());
    step.axis = Eigen::Vector3d(j.JointAxis().x(), j.JointAxis().y(), j.JointAxis().z());
    switch (j.getType()) {
      case KDL::Joint::None:
        step.type = JointType::fixed;
        break;
      case KDL::Joint::RotAxis:
      case KDL::Joint::RotX:
      case KDL::Joint::RotY:
      case KDL::Joint::RotZ:
        step.type = JointType::revolute;
        break;
      default:
        step.type = JointType::prismatic;
        break;
    }
    if (step.type != JointType::fixed) {
      step.axis.normalize();
      const auto uj = urdf->getJoint(j.getName());
      if (!uj || !uj->limits)
        throw std::runtime_error("robot model: " + origin + ": joint \"" + j.getName() +
                                 "\" has no <limit>");
      if (uj->type == urdf::Joint::CONTINUOUS) {
        lo.push_back(-M_PI);
        hi.push_back(M_PI);
      } else {
        if (!(uj->limits->lower < uj->limits->upper))
          throw std::runtime_error("robot model: " + origin + ": joint \"" + j.getName() +
                                   "\" has lower >= upper");
        lo.push_back(uj->limits->lower);
        hi.push_back(uj->limits->upper);
      }
      vel.push_back(uj->limits->velocity);
      eff.push_back(uj->limits->effort);
      m.names_.push_back(j.getName());
    }
    m.steps_.push_back(step);
  }
  const auto to_vec = [](const std::vector<double>& v) {
    return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
  };
  m.limits_ = {to_vec(lo), to_vec(hi), to_vec(vel), to_vec(eff)};
  // Reach bound: sum of distances between consecutive joint origins and the tip (triangle rule).
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> points;
  for (const auto& s : m.steps_) {
    if (s.type != JointType::fixed) points.push_back(t * s.origin);
    t = t * s.tip;
  }
  points.push_back(t.translation());
  m.shoulder_ = points.empty() ? Eigen::Vector3d::Zero() : points.front();
  for (size_t i = 1; i < points.size(); ++i) m.reach_ += (points[i] - points[i - 1]).norm();
  return m;
}

ArmModel ArmModel::with_tool(const geometry::Pose& tool, const std::string& link_name) const {
  ArmModel m = *this;
  Step step;
  step.type = JointType::fixed;
  step.origin = Eigen::Vector3d::Zero();
  step.axis = Eigen::Vector3d::UnitZ();
  step.tip = tool.isometry();
  m.steps_.push_back(step);
  m.link_names_.push_back(link_name);
  auto kdl = std::make_shared<KdlChain>(*kdl_);
  const auto& q = tool.orientation;
  kdl->chain.addSegment(KDL::Segment(
      link_name, KDL::Joint(KDL::Joint::None),
      KDL::Frame(KDL::Rotation::Quaternion(q.x(), q.y(), q.z(), q.w()),
                 KDL::Vector(tool.position.x(), tool.position.y(), tool.position.z()))));
  m.kdl_ = kdl;
  m.reach_ += tool.position.norm();  // the triangle rule's last leg
  return m;
}

// The joint's own motion at value q (identity for a fixed joint); the segment is that, then tip.
Eigen::Isometry3d ArmModel::joint_motion(const Step& s, double q) {
  Eigen::Isometry3d j = Eigen::Isometry3d::Identity();
  if (s.type == JointType::revolute) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(q, s.axis).toRotationMatrix();
    j.linear() = r;
    j.translation() = s.origin - r * s.origin;
  } else if (s.type == JointType::prismatic) {
    j.translation() = s.axis * q;
  }
  return j;
}

geometry::Pose ArmModel::fk(const Eigen::VectorXd& q) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  int k = 0;
  // Same order of products as fk_jacobian: the planner's errors and fk agree to the last bit.
  for (const auto& s : steps_)
    t = s.type == JointType::fixed ? t * s.tip : t * joint_motion(s, q[k++]) * s.tip;
  geometry::Pose p;
  p.position = t.translation();
  p.orientation = Eigen::Quaterniond(t.linear()).normalized();
  return p;
}

void ArmModel::link_frames(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& out) const {
  out.resize(steps_.size() + 1);
  out[0] = Eigen::Isometry3d::Identity();
  int k = 0;
  for (size_t i = 0; i < steps_.size(); ++i) {
    const auto& s = steps_[i];
    out[i + 1] =
        s.type == JointType::fixed ? out[i] * s.tip : out[i] * joint_motion(s, q[k++]) * s.tip;
  }
}

void ArmModel::fk_jacobian(const Eigen::VectorXd& q, geometry::Pose& tip, Jacobian& jac) const {
  jac.resize(6, dof());
  // Axis directions and points in the base frame, then columns once the tip is known.
  Eigen::Matrix<double, 3, Eigen::Dynamic> axes(3, dof()), points(3, dof());
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  int k = 0;
  for (const auto& s : steps_) {
    if (s.type == JointType::fixed) {
      t = t * s.tip;
      continue;
    }
    axes.col(k) = t.linear() * s.axis;
    points.col(k) = t * s.origin;
    Eigen::Isometry3d j = Eigen::Isometry3d::Identity();
    if (s.type == JointType::revolute) {
      const Eigen::Matrix3d r = Eigen::AngleAxisd(q[k], s.axis).toRotationMatrix();
      j.linear() = r;
      j.translation() = s.origin - r * s.origin;
    } else {
      j.translation() = s.axis * q[k];
    }
    t = t * j * s.tip;
    ++k;
  }
  const Eigen::Vector3d p = t.translation();
  k = 0;
  for (const auto& s : steps_) {
    if (s.type == JointType::fixed) continue;
    if (s.type == JointType::revolute) {
      jac.col(k).head<3>() = axes.col(k).cross(p - points.col(k));
      jac.col(k).tail<3>() = axes.col(k);
    } else {
      jac.col(k).head<3>() = axes.col(k);
      jac.col(k).tail<3>().setZero();
    }
    ++k;
  }
  tip.position = p;
  tip.orientation = Eigen::Quaterniond(t.linear()).normalized();
}

bool ArmModel::within_limits(const Eigen::VectorXd& q, double tol) const {
  if (q.size() != dof()) return false;
  for (int i = 0; i < dof(); ++i)
    if (!(q[i] >= limits_.lower[i] - tol && q[i] <= limits_.upper[i] + tol)) return false;
  return true;
}

}  // namespace gptpolicy::kinematics
