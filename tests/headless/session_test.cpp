// The session API the GUI loop builds on: no allocation per tick, live settings, reset, the
// ring log.
#include "app/lab/session.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <new>

#include "engine/model/dynamics.h"
#include "tests/common/new_counter.h"  // counts operator new in this program

namespace {

using armlab::sim::Session;

armlab::sim::Scenario Paper(std::vector<std::string> sets = {}) {
  return armlab::sim::LoadScenario(
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json", sets);
}

long AllocationsDuring(Session& s, int ticks) {
  return armlab::test::AllocationsDuring([&] {
    for (int i = 0; i < ticks; ++i) s.Step();
  });
}

int* g_sink = nullptr;

// The counter (tests/common/new_counter.h) sees this program's operator new: the tests that
// expect no allocation would pass on a dead counter too.
TEST(AllocationCounter, CountsAnAllocation) {
  EXPECT_EQ(armlab::test::AllocationsDuring([] { g_sink = new int(7); }), 1);
  delete g_sink;
}

// The disturbance fields' one declaration (ui/exchange/disturbance.h) is what the session
// takes and reports: each field's name is the state dump's, and its slider's ends read back.
TEST(Session, EveryDeclaredDisturbanceReadsBackAtTheEndsOfItsRange) {
  Session s(Paper({"duration_s=0.1"}));
  for (const armlab::ui::DisturbanceInfo& f : armlab::ui::kDisturbanceInfo) {
    EXPECT_STREQ(armlab::sim::ToString(f.field), f.name);
    EXPECT_LT(f.min, f.max) << f.name;
    for (double v : {f.min, f.max}) {
      s.SetDisturbance(f.field, v);
      EXPECT_EQ(s.Disturbance(f.field), v) << f.name;
    }
  }
}

TEST(Session, StepAllocatesNothing) {
  Session s(Paper({"duration_s=3"}));
  s.Step();  // first tick outside the count
  EXPECT_EQ(AllocationsDuring(s, 500), 0);
  s.InjectImpulse(Eigen::Vector3d(0.0, 0.0, 0.05));
  s.InjectForceStep(Eigen::Vector3d(5.0, 0.0, 0.0), 0.1);
  using F = armlab::sim::DisturbanceField;
  EXPECT_EQ(armlab::test::AllocationsDuring([&] {
              s.SetDisturbance(F::kSineAmplitude, 0.3);
              s.SetDisturbance(F::kCoulomb, 1.0);  // friction reaches the plant, no allocation
              s.SetDisturbance(F::kForceHeld, 1.0);
              s.SetDisturbance(F::kForceHeld, 0.0);
            }),
            0);
  EXPECT_EQ(AllocationsDuring(s, 1600), 0);  // across the scheduled 10 N step at t = 2 s
  EXPECT_EQ(s.status(), Session::Status::kRunning) << s.message();
  for (const char* name : {"smc_ndo", "pd_ndo", "fa_smc", "ctc", "smc_sign"}) {
    s.SetController(name);
    s.Step();
    EXPECT_EQ(AllocationsDuring(s, 50), 0) << name;
  }
}

TEST(Session, LiveSettingsKeepTimeAndState) {
  Session s(Paper({"duration_s=1"}));
  for (int i = 0; i < 200; ++i) ASSERT_TRUE(s.Step()) << s.message();
  const long tick = s.tick();
  const Eigen::VectorXd q = s.last().q;
  s.SetController("smc_ndo");
  EXPECT_EQ(s.controller_name(), "smc_ndo");
  EXPECT_EQ(s.tick(), tick);
  s.SetUncertainty(0.0);
  EXPECT_DOUBLE_EQ(s.nominal_model().bodies[1].mass, s.true_model().bodies[1].mass);
  EXPECT_EQ(s.controller_name(), "smc_ndo");
  s.SetParam("lambda", 20.0);
  bool found = false;
  for (const auto& p : s.Params()) found = found || (p.name == "lambda" && *p.value == 20.0);
  EXPECT_TRUE(found);
  EXPECT_THROW(s.SetParam("no_such_gain", 1.0), armlab::sim::ScenarioError);
  ASSERT_TRUE(s.Step());
  EXPECT_LT((s.last().q - q).norm(), 0.05);  // the plant kept its state across the switch
  EXPECT_EQ(s.metrics().ticks, tick + 1);    // metrics kept too

  s.Reset();
  EXPECT_EQ(s.tick(), 0);
  EXPECT_EQ(s.metrics().ticks, 0);
  EXPECT_EQ(s.log().rows(), 0u);
  s.RunToEnd();
  EXPECT_EQ(s.status(), Session::Status::kFinished);
  EXPECT_EQ(s.log().rows(), 1000u);
}

double Gain(Session& s, const std::string& name) {
  for (const auto& p : s.Params()) {
    if (p.name == name) return *p.value;
  }
  return -1.0;
}

TEST(Session, ScenarioGainOverridesFollowControllerSwitches) {
  Session s(Paper({"duration_s=1", "gains.ndo_c=77"}));
  EXPECT_EQ(Gain(s, "ndo_c"), 77.0);
  s.SetController("smc_ndo");
  EXPECT_EQ(Gain(s, "ndo_c"), 77.0);
  s.SetController("rbf_ndo");
  EXPECT_EQ(Gain(s, "ndo_c"), 77.0);
  s.SetParam("ndo_c", 30.0);
  s.SetUncertainty(0.2);  // the live gains are carried over the rebuilt controller
  EXPECT_EQ(Gain(s, "ndo_c"), 30.0);
  EXPECT_DOUBLE_EQ(s.uncertainty(), 0.2);
}

TEST(Session, DisturbancesReachThePlantsLumpedDisturbance) {
  Session s(Paper({"duration_s=1"}));
  armlab::sim::Disturbances d = s.disturbances();
  d.coulomb_Nm.setZero();
  d.viscous_Nms.setZero();
  d.tau_amp_Nm.setConstant(0.5);
  d.tau_phase_rad.setConstant(M_PI / 2);  // tau_d = 0.5 cos(t)
  s.SetDisturbances(d);
  for (int i = 0; i < 10; ++i) ASSERT_TRUE(s.Step());
  const int rho = s.layout().rho;
  const double* row = s.log().Row(s.log().rows() - 1);
  for (int j = 0; j < s.dof(); ++j) EXPECT_NEAR(row[rho + j], 0.5 * std::cos(0.0095), 1e-9) << j;
}

TEST(Session, RingLogKeepsTheNewestRows) {
  armlab::sim::SessionOptions o;
  o.log_capacity = 100;
  o.log_ring = true;
  Session s(Paper({"duration_s=1"}), o);
  for (int i = 0; i < 250; ++i) ASSERT_TRUE(s.Step());
  ASSERT_EQ(s.log().rows(), 100u);
  EXPECT_NEAR(s.log().Row(0)[0], 0.150, 1e-12);
  EXPECT_NEAR(s.log().Row(99)[0], 0.249, 1e-12);
}

}  // namespace

namespace {

// The Ctrl + right-drag spring (issue 9 item 6): a force on a point of the forearm towards a
// ray, through the plant's external wrench. It is stiffness x the distance to the ray, it is the
// plant's rho (here without friction and tau_d) on the joints up to the forearm only (J^T F:
// the wrist joints carry none of it), logged in the record, gone after the release; stepping
// with it allocates nothing; bad input changes nothing.
TEST(Session, GrabSpringPullsALinkThroughThePlant) {
  Session a(Paper({"duration_s=1"}));
  armlab::sim::Disturbances d = a.disturbances();
  d.coulomb_Nm.setZero();
  d.viscous_Nms.setZero();
  d.tau_amp_Nm.setZero();
  a.SetDisturbances(d);
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(a.Step());
  const int forearm = 3;  // link4 of r7f_arm.urdf: elbow (joint 4) to wrist
  ASSERT_LT(forearm + 1, a.dof());
  EXPECT_EQ(a.last().link_body, -1.0);
  EXPECT_EQ(a.last().rho.cwiseAbs().maxCoeff(), 0.0);
  const Eigen::Vector3d point(0.0175, -0.13275, 0.0);  // the middle of its link (URDF visual)
  EXPECT_FALSE(a.SetGrab(a.dof() + 5, point, Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ()));
  EXPECT_FALSE(a.SetGrab(forearm, point, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()));
  EXPECT_FALSE(a.SetGrab(forearm, point, Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::UnitZ()));
  EXPECT_EQ(a.grab_body(), -1);
  a.SetDisturbance(armlab::sim::DisturbanceField::kGrabStiffness, 400.0);
  EXPECT_EQ(a.Disturbance(armlab::sim::DisturbanceField::kGrabStiffness), 400.0);
  // A vertical ray 5 cm beside the forearm's middle (base frame).
  armlab::ArmData data(a.true_model());
  armlab::ForwardKinematics(a.true_model(), data, a.last().q);
  const Eigen::Vector3d origin = data.oMb[forearm] * point + Eigen::Vector3d(0.05, 0.0, 0.0);
  ASSERT_TRUE(a.SetGrab(forearm, point, origin, Eigen::Vector3d(0, 0, -3)));  // any length
  EXPECT_EQ(AllocationsDuring(a, 3), 0);
  const armlab::sim::Sample& x = a.last();
  EXPECT_EQ(x.link_body, forearm);
  Eigen::Vector3d to_ray = origin - x.p_link_m;
  to_ray.z() = 0.0;  // the nearest point of a vertical ray
  EXPECT_LT((x.f_link_N - 400.0 * to_ray).norm(), 1e-9) << x.f_link_N.transpose();
  EXPECT_GT(x.f_link_N.norm(), 15.0);
  std::cout << "rho of the pull: " << x.rho.transpose() << "\n";
  EXPECT_GT(x.rho.head(forearm + 1).cwiseAbs().maxCoeff(), 0.5);
  EXPECT_LT(x.rho.tail(a.dof() - forearm - 1).cwiseAbs().maxCoeff(), 1e-12);
  // The log row has it in the f_ext_link columns.
  const double* row = a.log().Row(a.log().rows() - 1);
  ASSERT_GE(a.layout().Column("f_ext_link_x_N"), 0);
  EXPECT_EQ(row[a.layout().Column("f_ext_link_x_N")], x.f_link_N.x());
  EXPECT_EQ(row[a.layout().Column("ext_link_body")], forearm);
  a.ReleaseGrab();
  ASSERT_TRUE(a.Step());
  EXPECT_EQ(a.last().link_body, -1.0);
  EXPECT_EQ(a.last().f_link_N, Eigen::Vector3d::Zero());
  ASSERT_TRUE(a.Step());
  EXPECT_EQ(a.last().rho.cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
