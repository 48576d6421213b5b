#include "gptpolicy/safety/trajectory_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <stdexcept>
#include <tuple>

namespace gptpolicy::safety {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
// A pair that starts under its margin may come this much closer while backing out: IK noise
// and EPA penetration depths that vary by a fraction of a millimetre between samples.
constexpr double kBackOutTolerance_m = 1e-3;
constexpr double kBackOutTolerance_rad = 1e-4;

std::string fmt(const char* f, double a) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, a);
  return buf;
}

std::string where(double t, int sample) {
  return "at t=" + fmt("%.2f", t) + " s (sample " + std::to_string(sample) + ")";
}

using PairKey = std::tuple<int, int, int, int, int>;  // kind, arm a, link a, arm b, link b

PairKey key_of(const PairDistance& p) {
  return {static_cast<int>(p.kind), p.a.arm, p.a.link, p.b.arm, p.b.link};
}

// How far a value is past the allowed bound (positive: violation), for the back-out rule.
double box_excess(const WorkspaceBox& box, const Eigen::Vector3d& p) {
  return std::max((box.min_xyz - p).maxCoeff(), (p - box.max_xyz).maxCoeff());
}

std::string vec3(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", v.x(), v.y(), v.z());
  return buf;
}

}  // namespace

std::string_view to_string(SafetyRejectionReason r) {
  switch (r) {
    case SafetyRejectionReason::collision:
      return "collision";
    case SafetyRejectionReason::clearance:
      return "clearance";
    case SafetyRejectionReason::workspace:
      return "workspace";
    case SafetyRejectionReason::tcp_travel:
      return "tcp_travel";
    case SafetyRejectionReason::joint_limit_margin:
      return "joint_limit_margin";
  }
  return "?";
}

nlohmann::json SafetyRejection::to_json() const {
  nlohmann::json j = {{"reason", to_string(reason)},
                      {"message", message},
                      {"time_s", time_s},
                      {"sample", sample},
                      {"limit", limit}};
  if (!arm.empty()) j["arm"] = arm;
  if (!body_a.empty()) {
    j["body_a"] = body_a;
    j["body_b"] = body_b;
  }
  if (reason == SafetyRejectionReason::collision || reason == SafetyRejectionReason::clearance)
    j["distance_m"] = distance_m;
  return j;
}

nlohmann::json SafetyVerdict::to_json() const {
  nlohmann::json minima_json = nlohmann::json::array();
  for (const auto& m : minima)
    minima_json.push_back({{"kind", m.kind},
                           {"body_a", m.body_a},
                           {"body_b", m.body_b},
                           {"distance_m", m.distance_m},
                           {"time_s", m.time_s}});
  nlohmann::json j = {
      {"collision_checked", true},
      {"accepted", accepted},
      {"min_separation_m", std::isfinite(min_separation_m) ? nlohmann::json(min_separation_m)
                                                           : nlohmann::json(nullptr)},
      {"near_miss", near_miss},
      {"minima", std::move(minima_json)},
      {"samples_checked", samples_checked}};
  if (rejection) j["rejection"] = rejection->to_json();
  return j;
}

SafetyVerdict check_plan(const CollisionModel& model, const motion::Plan& plan,
                         const std::vector<Eigen::VectorXd>& measured, CheckScratch& scratch) {
  SafetyVerdict v;
  if (!plan.accepted) return v;
  const auto& names = model.arm_names();
  const size_t arms = names.size();
  const auto& arm_model = model.arm_model();
  const auto& st = model.settings();
  if (measured.size() != arms || plan.arms.size() != arms)
    throw std::invalid_argument(
        "check_plan: the plan and the measured joints must have one "
        "entry per arm of the collision model");
  for (size_t a = 0; a < arms; ++a) {
    if (measured[a].size() != arm_model.dof())
      throw std::invalid_argument("check_plan: measured joints of " + names[a] +
                                  " do not fit the arm");
    if (plan.arms[a].moves &&
        (plan.arms[a].times.empty() || plan.arms[a].times.size() != plan.arms[a].joints.size()))
      throw std::invalid_argument("check_plan: the plan of " + names[a] + " has no samples");
  }

  // The checked instants: the union of every moving arm's sample times.
  auto& times = scratch.times;
  times.assign(1, 0.0);
  for (const auto& ap : plan.arms)
    if (ap.moves) times.insert(times.end(), ap.times.begin(), ap.times.end());
  std::sort(times.begin(), times.end());
  times.erase(std::unique(times.begin(), times.end(),
                          [](double x, double y) { return std::abs(x - y) < 1e-9; }),
              times.end());

  const double margin = st.min_separation_m;
  const double cutoff = std::max(st.min_separation_m, st.near_miss_m);
  const double limit_margin = st.joint_limit_margin_rad;
  const auto& lim = arm_model.limits();
  const int dof = arm_model.dof();

  // Per kind: the plan's minimum; the pair under its margin at the start and its start value.
  struct KindMin {
    bool found = false;
    double distance = kInf;
    std::string a, b;
    double time = 0.0;
  } kind_min[3];
  std::map<PairKey, double> start_pairs;  // pairs that began under their margin (back-out)
  std::vector<PairDistance> within;
  std::vector<PairKey> under;  // pairs under their margin at this sample

  // Per arm: the joints' and workspace's start violations (back-out), TCP path length.
  std::vector<Eigen::VectorXd> joint_start_excess(arms);
  std::vector<double> ws_start_excess(arms, -kInf);
  std::vector<double> travel(arms, 0.0);
  std::vector<Eigen::Vector3d> last_tcp(arms);

  auto reject = [&](SafetyRejectionReason reason, std::string message, double t, int sample,
                    double limit) {
    SafetyRejection r;
    r.reason = reason;
    r.message = std::move(message);
    r.time_s = t;
    r.sample = sample;
    r.limit = limit;
    v.rejection = std::move(r);
    return &*v.rejection;
  };

  auto& q = scratch.joints;
  q.resize(arms);
  std::vector<geometry::Pose> mounts_inv;
  for (const auto& m : model.mounts()) mounts_inv.push_back(m.inverse());

  for (size_t i = 0; i < times.size() && !v.rejection; ++i) {
    const double t = times[i];
    const int sample = static_cast<int>(i);
    for (size_t a = 0; a < arms; ++a)
      q[a] = plan.arms[a].moves ? (i == 0 ? measured[a] : motion::joints_at(plan.arms[a], t))
                                : measured[a];
    ++v.samples_checked;

    // Joint-limit margin (moving arms): sample 0 is the measured start; a joint that starts
    // inside the margin (or outside the range) may not go deeper while it is there.
    for (size_t a = 0; a < arms && !v.rejection; ++a) {
      if (!plan.arms[a].moves) continue;
      Eigen::VectorXd excess(dof);
      for (int j = 0; j < dof; ++j)
        excess[j] = std::max(lim.lower[j] + limit_margin - q[a][j],
                             q[a][j] - (lim.upper[j] - limit_margin));
      if (i == 0) {
        joint_start_excess[a] = excess;
        continue;
      }
      for (int j = 0; j < dof; ++j) {
        if (excess[j] <= 0.0) {
          joint_start_excess[a][j] = -kInf;  // back inside: the exemption ends
          continue;
        }
        if (excess[j] <= joint_start_excess[a][j] + kBackOutTolerance_rad) continue;
        const bool low = q[a][j] < 0.5 * (lim.lower[j] + lim.upper[j]);
        const double bound = low ? lim.lower[j] + limit_margin : lim.upper[j] - limit_margin;
        auto* r =
            reject(SafetyRejectionReason::joint_limit_margin,
                   "the plan brings " + names[a] + " " + arm_model.joint_names()[j] + " to " +
                       fmt("%.3f", q[a][j]) + " rad " + where(t, sample) + ", within " +
                       fmt("%.3f", limit_margin) + " rad of its " + (low ? "lower" : "upper") +
                       " limit " + fmt("%.3f", low ? lim.lower[j] : lim.upper[j]) +
                       " rad; choose a target that needs less rotation of that joint "
                       "(a pose closer to the arm's current one)",
                   t, sample, bound);
        r->arm = names[a];
        break;
      }
    }
    if (v.rejection) break;

    // Collision geometry at this instant (also the link frames for the TCPs below).
    const auto sep = model.separation(q, cutoff, scratch.collision, &within);

    // Workspace box and TCP travel (moving arms).
    for (size_t a = 0; a < arms && !v.rejection; ++a) {
      if (!plan.arms[a].moves) continue;
      const Eigen::Vector3d tcp_world = scratch.collision.link_frames[a].back().translation();
      const Eigen::Vector3d tcp = mounts_inv[a].transform(tcp_world);
      if (i > 0) travel[a] += (tcp - last_tcp[a]).norm();
      last_tcp[a] = tcp;
      const auto ws = st.workspace.find(names[a]);
      if (ws != st.workspace.end()) {
        const double ex = box_excess(ws->second, tcp);
        if (i == 0) {
          ws_start_excess[a] = ex;
        } else if (ex > 0.0 && ex > ws_start_excess[a] + kBackOutTolerance_m) {
          // The bound broken: the coordinate farthest outside its side of the box.
          Eigen::Index axis_lo = 0, axis_hi = 0;
          const double ex_lo = (ws->second.min_xyz - tcp).maxCoeff(&axis_lo);
          (tcp - ws->second.max_xyz).maxCoeff(&axis_hi);
          const double broken =
              ex_lo >= ex ? ws->second.min_xyz[axis_lo] : ws->second.max_xyz[axis_hi];
          auto* r = reject(SafetyRejectionReason::workspace,
                           "the plan takes the " + names[a] + " TCP to " + vec3(tcp) +
                               " m in its base frame " + where(t, sample) +
                               ", outside its workspace box " + vec3(ws->second.min_xyz) + " .. " +
                               vec3(ws->second.max_xyz) +
                               "; choose a target inside the workspace (above the table, within "
                               "reach in front of the arm)",
                           t, sample, broken);
          r->arm = names[a];
          r->distance_m = ex;
          break;
        } else if (ex <= 0.0) {
          ws_start_excess[a] = -kInf;
        }
      }
      if (travel[a] > st.max_tcp_travel_m) {
        auto* r =
            reject(SafetyRejectionReason::tcp_travel,
                   "the " + names[a] + " TCP would travel " + fmt("%.2f", travel[a]) + " m by " +
                       where(t, sample) + ", more than the " + fmt("%.2f", st.max_tcp_travel_m) +
                       " m allowed per request; split the motion into shorter requests",
                   t, sample, st.max_tcp_travel_m);
        r->arm = names[a];
        break;
      }
    }
    if (v.rejection) break;

    // Minima per kind over the plan.
    const Separation* kinds[3] = {&sep.arm_arm, &sep.arm_scene, &sep.fingertip_zone};
    for (int k = 0; k < 3; ++k) {
      const auto& s = *kinds[k];
      if (!s.valid) continue;
      auto& m = kind_min[k];
      if (!m.found || s.distance_m < m.distance) {
        m.found = true;
        m.distance = s.distance_m;
        m.a = s.a.name;
        m.b = s.b.name;
        m.time = t;
      }
    }

    // Collision and clearance, pair by pair: a pair under its margin at the start may stay
    // there only while it does not come closer than it started (it backs out).
    under.clear();
    for (const auto& p : within) {
      const bool zone = p.kind == PairKind::fingertip_zone;
      const double bound = zone ? 0.0 : margin;
      if (zone ? p.distance_m >= 0.0 : p.distance_m >= margin) continue;
      under.push_back(key_of(p));
      if (i == 0) {
        start_pairs[key_of(p)] = p.distance_m;
        continue;
      }
      const auto it = start_pairs.find(key_of(p));
      if (it != start_pairs.end() && p.distance_m >= it->second - kBackOutTolerance_m) continue;
      const bool contact = zone ? p.distance_m < 0.0 : p.distance_m <= 0.0;
      std::string advice;
      if (p.kind == PairKind::arm_arm)
        advice =
            "keep the arms apart: choose targets farther from the other arm, or move one "
            "arm out of the way first";
      else if (zone)
        advice = "the fingertips may touch " + p.b.name.substr(6) + " only " +
                 fmt("%.3f", st.fingertip_contact_depth_m) +
                 " m deep: choose a target higher above it";
      else
        advice = "keep " + p.a.name + " away from " + p.b.name.substr(6) +
                 ": choose a target higher or farther from it (only the fingertips may touch the "
                 "table)";
      std::string what = contact ? "into contact" : "closer than " + fmt("%.3f", margin) + " m";
      auto* r = reject(
          contact ? SafetyRejectionReason::collision : SafetyRejectionReason::clearance,
          "the plan brings " + p.a.name + " and " + p.b.name + " " + what + " " + where(t, sample) +
              " (distance " + fmt("%.4f", p.distance_m) + " m); " + advice,
          t, sample, bound);
      r->arm = p.kind == PairKind::arm_arm ? "" : names[p.a.arm];
      r->body_a = p.a.name;
      r->body_b = p.b.name;
      r->distance_m = p.distance_m;
      break;
    }
    // A pair that left its margin has backed out: coming back in is a new violation.
    for (auto it = start_pairs.begin(); it != start_pairs.end();)
      it = std::find(under.begin(), under.end(), it->first) == under.end() ? start_pairs.erase(it)
                                                                           : std::next(it);
  }

  const char* kind_names[3] = {"arm_arm", "arm_scene", "fingertip_zone"};
  v.min_separation_m = kInf;
  for (int k = 0; k < 3; ++k) {
    const auto& m = kind_min[k];
    if (!m.found) continue;
    v.minima.push_back({kind_names[k], m.a, m.b, m.distance, m.time});
    if (k != static_cast<int>(PairKind::fingertip_zone))
      v.min_separation_m = std::min(v.min_separation_m, m.distance);
  }
  v.near_miss = v.min_separation_m < st.near_miss_m;
  v.accepted = !v.rejection;
  return v;
}

}  // namespace gptpolicy::safety
