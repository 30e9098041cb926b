// The event detector (app/lab/events.h) on a live session: each kind of disturbance the
// GUI and the scenario inject is found at its tick, with figures that describe the response.
#include <gtest/gtest.h>

#include <cmath>

#include "app/lab/events.h"
#include "app/lab/session.h"

namespace {

using armlab::sim::EventKind;
using armlab::sim::Session;

// The paper's scenario without its own disturbances (friction, tau_d, the step at 2 s).
armlab::sim::Scenario Quiet(std::vector<std::string> sets = {}) {
  for (const char* s :
       {"disturbances.friction.coulomb_Nm=0", "disturbances.friction.viscous_Nms=0",
        "disturbances.joint_torque.amplitude_Nm=0", "disturbances.ee_force_step.magnitude_N=0"})
    sets.push_back(s);
  return armlab::sim::LoadScenario(
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json", sets);
}

void RunUntil(Session& s, double t) {
  while (s.time() < t - 1e-9 && s.Step()) {
  }
}

// Impulse, injected step (on and off), held force (on and off), a grab and its release and a
// branch mark: one event each, in order, at the tick the force changed.
TEST(SessionEvents, EveryInjectionIsOneEventOfItsKind) {
  // rbf_ndo (the observer takes the force away: each response settles), events from 1 s on,
  // once the networks have converged.
  Session s(Quiet({"duration_s=5", "events.window_s=0.4", "events.band_floor_m=5e-6"}));
  RunUntil(s, 1.0);
  s.InjectImpulse(Eigen::Vector3d(0.0, 0.0, -0.01));
  RunUntil(s, 1.5);
  s.InjectForceStep(Eigen::Vector3d(8.0, 0.0, 0.0), 0.5);
  RunUntil(s, 2.5);
  using F = armlab::sim::DisturbanceField;
  s.SetDisturbance(F::kForceMagnitude, 6.0);
  s.SetDisturbance(F::kForceHeld, 1.0);
  RunUntil(s, 3.0);
  s.SetDisturbance(F::kForceHeld, 0.0);
  RunUntil(s, 3.5);
  const armlab::ArmModel& model = s.true_model();
  const int body = model.tip().body;
  const Eigen::Vector3d p = s.last().p;
  // A spring the controller rides out within the window (the window's default, 5000 N/m, is
  // chosen to overpower the joints and move the arm visibly).
  s.SetDisturbance(F::kGrabStiffness, 200.0);
  ASSERT_TRUE(s.SetGrab(body, Eigen::Vector3d::Zero(), p + Eigen::Vector3d(0.0, 0.0, 0.05),
                        Eigen::Vector3d::UnitX()));
  RunUntil(s, 3.8);
  s.ReleaseGrab();
  RunUntil(s, 4.3);
  s.MarkEvent(EventKind::kBranch);
  RunUntil(s, 5.0);
  const auto& ev = s.events();
  const EventKind kinds[] = {EventKind::kImpulse, EventKind::kForceStepOn, EventKind::kForceStepOff,
                             EventKind::kHeldOn,  EventKind::kHeldOff,     EventKind::kPerturbation,
                             EventKind::kRelease, EventKind::kBranch};
  const double times[] = {1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 3.8, 4.3};
  ASSERT_EQ(ev.size(), 8u);
  for (size_t i = 0; i < ev.size(); ++i) {
    EXPECT_EQ(ev[i].kind, kinds[i]) << i << " " << armlab::sim::ToString(ev[i].kind);
    EXPECT_NEAR(ev[i].t_s, times[i], 1e-9) << i;
    EXPECT_FALSE(ev[i].open && i + 1 < ev.size()) << i;
  }
  // The impulse: 0.01 N s over one tick, 10 N at the tip for 1 ms.
  EXPECT_NEAR(ev[0].force_change_N.z(), -10.0, 1e-9);
  // Each force moved the tip, peaked after the event and came back into the band within its
  // window (the next event 0.3 - 0.5 s later).
  for (size_t i = 0; i < 7; ++i) {
    EXPECT_GT(ev[i].peak_deviation_m, ev[i].band_m) << i;
    EXPECT_GT(ev[i].time_to_peak_s, 0.0) << i;
    EXPECT_TRUE(ev[i].settled) << i;
    EXPECT_GT(ev[i].settling_time_s, ev[i].time_to_peak_s) << i;
    EXPECT_LT(ev[i].settling_time_s, ev[i].observed_s) << i;
    EXPECT_GT(ev[i].iae_m_s, 0.0) << i;
    EXPECT_GT(ev[i].itae_m_s2, 0.0) << i;
    EXPECT_GE(ev[i].peak_torque_Nm, ev[i].torque_rms_Nm) << i;
    EXPECT_NEAR(ev[i].band_m, std::max(0.02 * ev[i].peak_deviation_m, 5e-6), 1e-18) << i;
  }
  // The step's on and off move the tip the opposite way by about as much.
  EXPECT_NEAR(ev[2].peak_deviation_m / ev[1].peak_deviation_m, 1.0, 0.3);
  // The window closes after 0.4 s (the branch's), so nothing stays open at the end.
  EXPECT_FALSE(ev.back().open);
  EXPECT_NEAR(ev.back().observed_s, 0.4, 1e-9);
  // Reset clears them.
  s.Reset();
  EXPECT_TRUE(s.events().empty());
}

// The expect entries on events: a bound on every event, NaN (not settled) fails.
TEST(SessionEvents, ExpectationsOnEventsCheckEveryEvent) {
  armlab::sim::Scenario sc = Quiet({"duration_s=1.0", "events.window_s=0.3"});
  armlab::sim::Expectation x;
  x.metric = "events.peak_deviation_m";
  x.is_max = true;
  x.bound = 1.0;
  sc.expect = {x};
  std::vector<armlab::sim::ResponseEvent> none;
  ASSERT_EQ(armlab::sim::CheckEventExpectations(sc, none).size(), 1u);
  armlab::sim::ResponseEvent a, b;
  a.peak_deviation_m = 0.5;
  b.peak_deviation_m = 2.0;
  EXPECT_TRUE(armlab::sim::CheckEventExpectations(sc, {a}).empty());
  const auto failed = armlab::sim::CheckEventExpectations(sc, {a, b});
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_NE(failed[0].find("events.peak_deviation_m = 2 > 1"), std::string::npos) << failed[0];
  sc.expect[0].metric = "events.settling_time_s";
  b.settled = false;
  b.settling_time_s = NAN;
  b.observed_s = 0.3;
  const auto unsettled = armlab::sim::CheckEventExpectations(sc, {b});
  ASSERT_EQ(unsettled.size(), 1u);
  EXPECT_NE(unsettled[0].find("not settled"), std::string::npos) << unsettled[0];
  EXPECT_DOUBLE_EQ(armlab::sim::WorstEventValue({a, b}, "settling_time_s"), 0.3);
}

}  // namespace
