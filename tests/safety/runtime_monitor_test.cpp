#include "gptpolicy/safety/runtime_monitor.hpp"

#include <gtest/gtest.h>

#include "safety_test_support.hpp"

namespace gptpolicy::safety {
namespace {

using namespace safety::testing;

// Two YAM arms at home; the contacts are what the backend reports.
struct Rig {
  const robot::RobotProfile& p = profile("yam");
  CollisionModel model = model_of(p, p.safety);
  TickMeasurement tick(double t, int contacts) const {
    TickMeasurement m;
    m.time_s = t;
    m.joints = {p.home_joints, p.home_joints};
    m.arm_arm_contacts = contacts;
    return m;
  }
};

TEST(RuntimeMonitor, ContactRunsCountOnceAndIntervene) {
  Rig rig;
  RuntimeMonitor mon(rig.model);
  EXPECT_FALSE(mon.check(rig.tick(0.0, 0)));
  const auto i1 = mon.check(rig.tick(0.002, 2));
  ASSERT_TRUE(i1);
  EXPECT_EQ(i1->reason, "arm_arm_contact");
  EXPECT_DOUBLE_EQ(i1->time_s, 0.002);
  mon.observe(rig.tick(0.004, 1));  // the same contact, held
  mon.observe(rig.tick(0.006, 0));
  mon.observe(rig.tick(0.008, 3));  // a new contact
  EXPECT_EQ(mon.counters().arm_arm_contacts, 2);
  EXPECT_EQ(mon.counters().interventions, 1);
  const auto j = mon.counters().to_json();
  EXPECT_EQ(j["arm_arm_contacts"], 2);
  EXPECT_EQ(j["interventions"], 1);
  EXPECT_EQ(i1->to_json()["reason"], "arm_arm_contact");
  mon.reset();
  EXPECT_EQ(mon.counters().arm_arm_contacts, 0);
  EXPECT_EQ(mon.counters().interventions, 0);
  EXPECT_TRUE(mon.counters().to_json()["min_separation_m"].is_null());
}

// Measured joints that bring the arms together: both first joints turn the arms towards each
// other about their bases, so the separation falls steadily from far apart to overlapping.
struct Approach {
  const robot::RobotProfile& p = profile("yam");
  CollisionModel model = model_of(p, p.safety);
  CollisionScratch scratch;
  //! Joints of both arms with their first joints turned by a (rad) towards each other.
  std::vector<Eigen::VectorXd> at(double a) const {
    Eigen::VectorXd l = p.home_joints, r = p.home_joints;
    l[0] -= a;
    r[0] += a;
    return {l, r};
  }
  double separation(double a) { return model.separation(at(a), 0.05, scratch).arm_arm.distance_m; }
  //! The turn at which the separation crosses d (bisection on the monotone approach).
  double turn_for(double d) {
    double lo = 0.0, hi = 1.5;
    for (int i = 0; i < 60; ++i) {
      const double mid = 0.5 * (lo + hi);
      (separation(mid) > d ? lo : hi) = mid;
    }
    return lo;
  }
};

TEST(RuntimeMonitor, NearMissesMinSeparationAndTheHardMargin) {
  Approach ap;
  ASSERT_GT(ap.separation(0.0), 0.1);
  ASSERT_LT(ap.separation(1.5), 0.0);
  RuntimeMonitor mon(ap.model);
  auto tick = [&](double t, double a) {
    TickMeasurement m;
    m.time_s = t;
    m.joints = ap.at(a);
    m.arm_arm_contacts = 0;  // the simulator saw no contact
    return m;
  };
  const double far = 0.0, near = ap.turn_for(0.02), hard = ap.turn_for(0.001);
  EXPECT_FALSE(mon.check(tick(0.0, far)));
  EXPECT_FALSE(mon.check(tick(0.1, near)));  // a near miss, above the hard margin
  EXPECT_FALSE(mon.check(tick(0.2, near)));  // the same near miss
  EXPECT_FALSE(mon.check(tick(0.3, far)));
  EXPECT_FALSE(mon.check(tick(0.4, near)));  // a second one
  EXPECT_EQ(mon.counters().near_misses, 2);
  EXPECT_EQ(mon.counters().interventions, 0);
  EXPECT_NEAR(mon.counters().min_separation_m, 0.02, 1e-6);
  const auto stop = mon.check(tick(0.5, hard));
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->reason, "separation");
  EXPECT_NEAR(stop->separation_m, 0.001, 1e-6);
  EXPECT_EQ(stop->body_a.rfind("left/", 0), 0u);
  EXPECT_EQ(stop->body_b.rfind("right/", 0), 0u);
  EXPECT_EQ(mon.counters().interventions, 1);
  EXPECT_EQ(mon.counters().near_misses, 2);  // still the second run
  EXPECT_NEAR(mon.counters().min_separation_m, 0.001, 1e-6);
  // observe() only counts: no intervention under the hard margin.
  mon.observe(tick(0.6, hard));
  EXPECT_EQ(mon.counters().interventions, 1);
}

TEST(RuntimeMonitor, UnknownContactSensingFallsBackOnTheGeometry) {
  Approach ap;
  RuntimeMonitor mon(ap.model);
  TickMeasurement m;
  m.joints = ap.at(1.5);  // overlapping
  m.arm_arm_contacts = -1;
  const auto stop = mon.check(m);
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->reason, "arm_arm_contact");
  EXPECT_EQ(mon.counters().arm_arm_contacts, 1);
  // Joints that do not fit the model: contacts alone decide, nothing throws.
  TickMeasurement bad;
  bad.joints = {Eigen::VectorXd::Zero(2)};
  bad.arm_arm_contacts = 0;
  EXPECT_FALSE(mon.check(bad));
}

}  // namespace
}  // namespace gptpolicy::safety

namespace gptpolicy::safety {
namespace {

TEST(RuntimeMonitor, BetweenMeasurementsTheClosingSpeedBoundsTheSeparationAndContactsStillStop) {
  Approach ap;
  const auto& st = ap.model.settings();
  RuntimeMonitor mon(ap.model);
  auto tick = [&](double t, double a, int contacts) {
    TickMeasurement m;
    m.time_s = t;
    m.joints = ap.at(a);
    m.arm_arm_contacts = contacts;
    return m;
  };
  const double d0 = ap.separation(0.0), near = ap.turn_for(0.02);
  EXPECT_FALSE(mon.check(tick(0.0, 0.0, 0)));
  EXPECT_NEAR(mon.counters().min_separation_m, d0, 1e-6);
  // Arms cannot reach the near-miss distance this soon: the jump is not measured.
  const double soonest = (d0 - st.near_miss_m) / st.max_closing_speed_mps;
  EXPECT_FALSE(mon.check(tick(0.5 * soonest, near, 0)));
  EXPECT_EQ(mon.counters().near_misses, 0);
  EXPECT_NEAR(mon.counters().min_separation_m, d0, 1e-6);
  // A sensed contact is looked at every tick.
  const auto stop = mon.check(tick(0.6 * soonest, near, 1));
  ASSERT_TRUE(stop);
  EXPECT_EQ(stop->reason, "arm_arm_contact");
  // Once they could have, the separation is measured again.
  mon.observe(tick(soonest + 1e-6, near, 0));
  EXPECT_EQ(mon.counters().near_misses, 1);
  EXPECT_NEAR(mon.counters().min_separation_m, 0.02, 1e-6);
}

}  // namespace
}  // namespace gptpolicy::safety
