// Motion figures of issue 3: profile time, IK per solve (ours vs KDL's LMA on the same targets),
// and a full bimanual 0.3 m move_to plan.
#include <benchmark/benchmark.h>

#include <kdl/chainiksolverpos_lma.hpp>
#include <map>
#include <random>

#include "gptpolicy/kinematics/kdl_chain.hpp"
#include "gptpolicy/motion/planner.hpp"
#include "gptpolicy/motion/profile.hpp"
#include "gptpolicy/robot/robot_profile.hpp"

namespace {

using namespace gptpolicy;

const robot::RobotProfile& yam() {
  static const robot::RobotProfile p = robot::load_robot_profile("yam");
  return p;
}

void BM_ProfileRestToRest(benchmark::State& state) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.1, 10.0);
  std::vector<double> d(1024);
  for (double& x : d) x = u(rng);
  size_t i = 0;
  for (auto _ : state) {
    auto p = motion::ProgressProfile::rest_to_rest(d[i++ & 1023], {1.0, 2.0, 12.0});
    benchmark::DoNotOptimize(p);
  }
}
BENCHMARK(BM_ProfileRestToRest);

// Random reachable targets, each seeded from a neighbouring path sample (about 5 mm away).
struct IkCase {
  geometry::Pose target;
  Eigen::VectorXd seed;
};

// Arg 0: YAM's 6-joint arm; 1: Morphi Kino's 7-joint arm (issue 14) with its profile's IK options.
const robot::RobotProfile& ik_profile(int robot) {
  static const robot::RobotProfile kino = robot::load_robot_profile("kino");
  return robot == 1 ? kino : yam();
}

const std::vector<IkCase>& ik_cases(int robot) {
  static std::map<int, std::vector<IkCase>> all;
  auto& cases = all[robot];
  if (!cases.empty()) return cases;
  const auto& m = ik_profile(robot).model;
  const int dof = m.dof();
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 4096; ++i) {
    Eigen::VectorXd q(dof);
    for (int k = 0; k < dof; ++k)
      q[k] = std::uniform_real_distribution<double>(m.limits().lower[k] + 0.1,
                                                    m.limits().upper[k] - 0.1)(rng);
    Eigen::VectorXd seed = q;
    for (int k = 0; k < dof; ++k) seed[k] += 0.01 * n(rng);
    cases.push_back({m.fk(q), seed.cwiseMax(m.limits().lower).cwiseMin(m.limits().upper)});
  }
  return cases;
}

void BM_IkDampedLeastSquares(benchmark::State& state) {
  const int robot = static_cast<int>(state.range(0));
  const auto& prof = ik_profile(robot);
  const auto& m = prof.model;
  const auto& cases = ik_cases(robot);
  kinematics::IkScratch scratch;
  size_t i = 0, ok = 0, n = 0;
  for (auto _ : state) {
    const auto& c = cases[i++ % cases.size()];
    const auto r = kinematics::solve_ik(m, c.target, c.seed, prof.motion.ik, scratch);
    ok += r.accepted;
    ++n;
  }
  state.SetLabel(prof.name);
  state.counters["success"] = static_cast<double>(ok) / static_cast<double>(n);
  state.counters["failures"] = static_cast<double>(n - ok);
  state.counters["solves"] = static_cast<double>(n);
}
BENCHMARK(BM_IkDampedLeastSquares)->Arg(0)->Arg(1);

void BM_IkKdlLma(benchmark::State& state) {
  const int robot = static_cast<int>(state.range(0));
  const auto& prof = ik_profile(robot);
  const auto& m = prof.model;
  const auto& cases = ik_cases(robot);
  const double tol_m = prof.motion.ik.execution_tolerance_m;
  const double tol_rad = prof.motion.ik.execution_tolerance_rad;
  // Same numerical tolerances; LMA weighs rotation like ours (0.2 m per rad).
  Eigen::Matrix<double, 6, 1> w;
  w << 1, 1, 1, 0.2, 0.2, 0.2;
  KDL::ChainIkSolverPos_LMA lma(kdl_chain(m), w, 1e-5, 100);
  KDL::JntArray seed(m.dof()), out(m.dof());
  size_t i = 0, ok = 0, n = 0;
  for (auto _ : state) {
    const auto& c = cases[i++ % cases.size()];
    seed.data = c.seed;
    const auto& p = c.target;
    KDL::Frame f(KDL::Rotation::Quaternion(p.orientation.x(), p.orientation.y(), p.orientation.z(),
                                           p.orientation.w()),
                 KDL::Vector(p.position.x(), p.position.y(), p.position.z()));
    lma.CartToJnt(seed, f, out);
    // KDL's LMA knows no joint bounds: count success as within tolerance and within bounds.
    const auto [em, er] = kinematics::pose_residual(m, out.data, p);
    ok += em <= tol_m && er <= tol_rad && m.within_limits(out.data);
    ++n;
  }
  state.SetLabel(prof.name);
  state.counters["success"] = static_cast<double>(ok) / static_cast<double>(n);
  state.counters["failures"] = static_cast<double>(n - ok);
  state.counters["solves"] = static_cast<double>(n);
}
BENCHMARK(BM_IkKdlLma)->Arg(0)->Arg(1);

void BM_PlanBimanualMoveTo30cm(benchmark::State& state) {
  const auto& prof = yam();
  motion::Planner planner(prof.model, prof.motion);
  motion::PlanScratch scratch;
  const std::vector<Eigen::VectorXd> q0 = {prof.home_joints, prof.home_joints};
  const geometry::Pose home = prof.model.fk(prof.home_joints);
  motion::Waypoint w(2);
  w[0] = home;
  w[0]->position += Eigen::Vector3d(-0.077, 0.15, -0.243).normalized() * 0.3;
  w[1] = home;
  w[1]->position += Eigen::Vector3d(-0.077, -0.15, -0.243).normalized() * 0.3;
  const std::vector<std::string> arms = {"left", "right"};
  bool accepted = true;
  int samples = 0;
  for (auto _ : state) {
    const auto plan = planner.plan({w}, q0, arms, scratch);
    accepted = accepted && plan.accepted;
    samples = plan.accepted ? plan.arms[0].ik_samples + plan.arms[1].ik_samples : 0;
    benchmark::DoNotOptimize(plan);
  }
  state.counters["accepted"] = accepted;
  state.counters["ik_samples"] = samples;
}
BENCHMARK(BM_PlanBimanualMoveTo30cm)->Unit(benchmark::kMillisecond);

}  // namespace
