#include "gptpolicy/sim/human_partner.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "gptpolicy/sim/sim_robot.hpp"

namespace gptpolicy::sim {
namespace {

using nlohmann::json;

Eigen::Vector3d vec3_of(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3)
    throw std::runtime_error("field \"" + field + "\": is not three numbers");
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) {
    if (!j[static_cast<std::size_t>(i)].is_number() ||
        !std::isfinite(j[static_cast<std::size_t>(i)].get<double>()))
      throw std::runtime_error("field \"" + field + "\": is not three finite numbers");
    v[i] = j[static_cast<std::size_t>(i)].get<double>();
  }
  return v;
}

// [lo, hi] with 0 < lo <= hi <= 30 s.
std::pair<double, double> seconds_range(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 2 || !j[0].is_number() || !j[1].is_number())
    throw std::runtime_error("field \"" + field + "\": is not [low, high]");
  const double lo = j[0].get<double>(), hi = j[1].get<double>();
  if (!(lo > 0.0) || !(hi >= lo) || !(hi <= 30.0))
    throw std::runtime_error("field \"" + field + "\": must be seconds with 0 < low <= high <= 30");
  return {lo, hi};
}

Eigen::Vector3d geom_point(const mjData* d, int g, const Eigen::Vector3d& local) {
  const Eigen::Map<const Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>> rot(d->geom_xmat + 9 * g);
  return Eigen::Vector3d(d->geom_xpos + 3 * g) + rot * local;
}

}  // namespace

double WorldBox::distance(const Eigen::Vector3d& p) const {
  return (p - p.cwiseMax(lo).cwiseMin(hi)).norm();
}

WorldBox WorldBox::from_json(const json& j, const std::string& field) {
  if (!j.is_object()) throw std::runtime_error("field \"" + field + "\": is not an object");
  WorldBox b;
  if (!j.contains("lo") || !j.contains("hi"))
    throw std::runtime_error("field \"" + field + "\": needs \"lo\" and \"hi\"");
  b.lo = vec3_of(j["lo"], field + ".lo");
  b.hi = vec3_of(j["hi"], field + ".hi");
  if ((b.hi - b.lo).minCoeff() <= 0.0)
    throw std::runtime_error("field \"" + field + "\": hi must exceed lo on every axis");
  return b;
}

json WorldBox::to_json() const {
  return {{"lo", {lo.x(), lo.y(), lo.z()}}, {"hi", {hi.x(), hi.y(), hi.z()}}};
}

double geom_box_distance(const mjModel* m, const mjData* d, int g, const WorldBox& box) {
  const mjtNum* size = m->geom_size + 3 * g;
  double best = std::numeric_limits<double>::infinity();
  switch (m->geom_type[g]) {
    case mjGEOM_SPHERE:
      best = box.distance(geom_point(d, g, Eigen::Vector3d::Zero())) - size[0];
      break;
    case mjGEOM_CAPSULE: {
      // Samples no farther apart than the radius: the sampled distance errs by under r/8.
      const int n = std::max(2, static_cast<int>(std::ceil(2.0 * size[1] / size[0])) + 1);
      for (int i = 0; i < n; ++i) {
        const double z = -size[1] + 2.0 * size[1] * i / (n - 1);
        best = std::min(best, box.distance(geom_point(d, g, {0, 0, z})) - size[0]);
      }
      break;
    }
    case mjGEOM_BOX:
      for (int i = -1; i <= 1; ++i)
        for (int j = -1; j <= 1; ++j)
          for (int k = -1; k <= 1; ++k)
            best = std::min(
                best, box.distance(geom_point(d, g, {i * size[0], j * size[1], k * size[2]})));
      break;
    default:
      best = box.distance(geom_point(d, g, Eigen::Vector3d::Zero())) - m->geom_rbound[g];
  }
  return std::max(0.0, best);
}

std::vector<int> hand_geoms(const mjModel* m) {
  std::vector<int> out;
  const int hand = mj_name2id(m, mjOBJ_BODY, kHumanHandBody);
  if (hand < 0) return out;
  for (int g = m->body_geomadr[hand]; g >= 0 && g < m->body_geomadr[hand] + m->body_geomnum[hand];
       ++g)
    if (m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0) out.push_back(g);
  return out;
}

bool geoms_in_box(const mjModel* m, const mjData* d, const std::vector<int>& geoms,
                  const WorldBox& box) {
  return std::any_of(geoms.begin(), geoms.end(),
                     [&](int g) { return geom_box_distance(m, d, g, box) <= 0.0; });
}

PartnerTiming PartnerTiming::from_json(const json& j, const std::string& field) {
  PartnerTiming t;
  if (!j.is_object()) throw std::runtime_error("field \"" + field + "\": is not an object");
  if (j.contains("reaction_s"))
    std::tie(t.reaction_min_s, t.reaction_max_s) =
        seconds_range(j["reaction_s"], field + ".reaction_s");
  if (j.contains("move_s"))
    std::tie(t.move_min_s, t.move_max_s) = seconds_range(j["move_s"], field + ".move_s");
  return t;
}

HumanPartner::HumanPartner(SimRobot& robot, std::uint32_t seed, PartnerTiming timing,
                           WorldBox workspace, double grasp_reach_m, double decision_period_s)
    : seed_(seed),
      timing_(timing),
      workspace_(workspace),
      reach_m_(grasp_reach_m),
      period_s_(decision_period_s),
      rng_(seed) {
  const mjModel* m = robot.model();
  hand_geoms_ = hand_geoms(m);
  if (hand_geoms_.empty())
    throw std::runtime_error("human partner: the scene has no hand (human_hand_xml)");
  for (const auto& name : robot_body_names(robot.profile())) {
    const int b = mj_name2id(m, mjOBJ_BODY, name.c_str());
    if (b < 0) continue;
    for (int g = m->body_geomadr[b]; g >= 0 && g < m->body_geomadr[b] + m->body_geomnum[b]; ++g)
      if (m->geom_contype[g] != 0 || m->geom_conaffinity[g] != 0) arm_geoms_.push_back(g);
    for (int j = m->body_jntadr[b]; j >= 0 && j < m->body_jntadr[b] + m->body_jntnum[b]; ++j)
      arm_dofs_.push_back(m->jnt_dofadr[j]);
  }
  for (const auto& arm : robot.arm_names()) {
    const int s = mj_name2id(m, mjOBJ_SITE, (arm + "_tcp").c_str());
    if (s >= 0) tcp_sites_.push_back(s);
  }
  next_idle_s_ = robot.now();
  in_workspace_ = geoms_in_box(m, robot.data(), hand_geoms_, workspace_);
}

void HumanPartner::step(SimRobot& robot) {
  const double now = robot.now();
  if (player_) {
    player_->follow(player_->time_s());
    PartnerAction& a = actions_.back();
    const bool inside = geoms_in_box(robot.model(), robot.data(), hand_geoms_, workspace_);
    if (inside && a.entered_s < 0) a.entered_s = now;
    if (!inside && in_workspace_ && a.entered_s >= 0 && a.left_s < 0) {
      a.left_s = now;
      in_workspace_ = false;
      left_workspace(robot, a);
    }
    in_workspace_ = inside;
    if (player_->time_s() + 1e-9 >= player_->duration_s()) {
      a.end_s = now;
      player_.reset();
      next_idle_s_ = now;
      finished(robot, a);
    }
    return;
  }
  if (now + 1e-9 < next_idle_s_) return;
  next_idle_s_ = now + period_s_;
  idle(robot);
}

void HumanPartner::start_action(SimRobot& robot, std::string what, HumanScript script,
                                double move_s, double cue_s, json detail) {
  if (player_) throw std::logic_error("human partner: an action is already playing");
  double total = 0.0;
  for (const auto& k : script.keyframes) total += k.duration_s;
  if (total > 0.0)
    for (auto& k : script.keyframes) k.duration_s *= move_s / total;
  script.hold_end_s = 0.0;
  PartnerAction a;
  a.what = std::move(what);
  a.cue_s = cue_s;
  a.start_s = robot.now() + HumanHandPlayer::kLeadIn_s;
  a.detail = std::move(detail);
  a.detail["move_s"] = move_s;
  actions_.push_back(std::move(a));
  // The player ends with a still second at rest after the last keyframe (its way back from
  // rest to rest): the action's end.
  player_ = std::make_unique<HumanHandPlayer>(robot, std::move(script), reach_m_, 0.0);
}

double HumanPartner::draw_reaction_s() {
  return std::uniform_real_distribution<double>(timing_.reaction_min_s,
                                                timing_.reaction_max_s)(rng_);
}

double HumanPartner::draw_move_s() {
  return std::uniform_real_distribution<double>(timing_.move_min_s, timing_.move_max_s)(rng_);
}

void HumanPartner::say(double t_s, std::string text) {
  pending_.push_back({t_s, text});
  said_.push_back({t_s, std::move(text)});
}

std::vector<ActorMessage> HumanPartner::take_messages() {
  std::vector<ActorMessage> out;
  out.swap(pending_);
  return out;
}

bool HumanPartner::arms_clear_of(SimRobot& robot, const WorldBox& box, double clearance_m) const {
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  for (int g : arm_geoms_)
    if (geom_box_distance(m, d, g, box) < clearance_m) return false;
  for (int s : tcp_sites_)
    if (box.distance(Eigen::Vector3d(d->site_xpos + 3 * s)) < clearance_m) return false;
  return true;
}

bool HumanPartner::arms_still(SimRobot& robot, double max_speed_radps) const {
  const mjData* d = robot.data();
  return std::all_of(arm_dofs_.begin(), arm_dofs_.end(),
                     [&](int dof) { return std::abs(d->qvel[dof]) <= max_speed_radps; });
}

std::vector<std::string> HumanPartner::held() const {
  return player_ ? player_->held() : std::vector<std::string>{};
}

json HumanPartner::record() const {
  json actions = json::array();
  for (const auto& a : actions_)
    actions.push_back({{"what", a.what},
                       {"cue_s", a.cue_s},
                       {"start_s", a.start_s},
                       {"entered_s", a.entered_s},
                       {"left_s", a.left_s},
                       {"end_s", a.end_s},
                       {"detail", a.detail}});
  json messages = json::array();
  for (const auto& m : said_) messages.push_back({{"t_s", m.t_s}, {"text", m.text}});
  json r = {{"seed", seed_},
            {"timing",
             {{"reaction_s", {timing_.reaction_min_s, timing_.reaction_max_s}},
              {"move_s", {timing_.move_min_s, timing_.move_max_s}}}},
            {"workspace", workspace_.to_json()},
            {"actions", actions},
            {"messages", messages}};
  r.update(record_extra());
  return r;
}

}  // namespace gptpolicy::sim
