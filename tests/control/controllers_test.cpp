#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "control/controller.h"
#include "engine/model/dynamics.h"
#include "test_util.h"
#include "tests/common/arm_sim.h"

namespace armlab::control {
namespace {

using testing::Arm;

std::unique_ptr<Controller> Make(const std::string& name, const ArmModel& nominal,
                                 const std::string& set = "default") {
  return MakeController(name, name == "ctc" ? Arm() : nominal, set);
}

// The task's joint states every 10 ms over [0, duration] (what the session passes to
// Controller::SetOperatingRegion).
void GiveRegion(Controller* c, const testing::RefFn& ref, double duration) {
  const int n = Arm().dof();
  const int count = static_cast<int>(duration / 0.01) + 1;
  Eigen::MatrixXd q(n, count), qd(n, count);
  JointReference r;
  for (int s = 0; s < count; ++s) {
    ref(0.01 * s, &r);
    q.col(s) = r.q;
    qd.col(s) = r.qd;
  }
  c->SetOperatingRegion(q, qd);
  c->Reset(q.col(0), qd.col(0));
}

// Smooth joint trajectory around the spiral's start pose: q_i = q0_i + 0.2 sin(w_i t).
testing::RefFn Sines() {
  const Eigen::VectorXd q0 = testing::SpiralSeed(Arm());
  const Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(Arm().dof(), 1.0, 2.0);
  return [q0, w](double t, JointReference* r) {
    r->q = q0 + 0.2 * (w * t).array().sin().matrix();
    r->qd = 0.2 * w.cwiseProduct((w * t).array().cos().matrix());
    r->qdd = -0.2 * w.cwiseAbs2().cwiseProduct((w * t).array().sin().matrix());
  };
}

// Each controller on the Eigen plant: friction 2 sign(qd) + 0.8 qd, tau_d = 0.8 sin t, the
// nominal model +50 % (ctc: the exact model), 1.5 s of the sines. Bounds: the measured RMS
// error of joints 1-4 (the ones that move the tip) with ~50 % margin: measured 2.80e-4
// (rbf_ndo, model-free, learning from zero weights over these 1.5 s), 1.20e-4 (smc_ndo), 1.49e-4
// (pd_ndo), 1.19e-2 (smc_sign), 1.14e-2 (fa_smc), 1.71e-2 rad (ctc: exact M, C, G but no friction
// knowledge and no observer).
TEST(Controllers, TrackSmoothJointTrajectoryOnTheEigenPlant) {
  const ArmModel nominal = ScaleInertia(Arm(), 1.5);
  testing::SimOptions so;
  so.duration = 1.5;
  so.force = 0;
  const std::map<std::string, double> bound = {{"rbf_ndo", 4.2e-4}, {"smc_ndo", 1.4e-4},
                                               {"pd_ndo", 1.8e-4},  {"smc_sign", 3.3e-2},
                                               {"fa_smc", 3.3e-2},  {"ctc", 4.8e-2}};
  for (const auto& name : ControllerNames()) {
    auto c = Make(name, nominal);
    GiveRegion(c.get(), Sines(), so.duration);
    testing::ArmSim sim(Arm(), so);
    const auto r = sim.Run(*c, Sines());
    ASSERT_FALSE(r.diverged) << name << " at t = " << r.t_end;
    const double rms = r.joint_rms.head(4).maxCoeff();
    std::printf("%-9s joint rms (1-4) %.3e rad, joints 5-6 %.3e rad\n", name.c_str(), rms,
                r.joint_rms.tail(2).maxCoeff());
    EXPECT_LT(rms, bound.at(name)) << name;
  }
}

// The paper scenario on the Eigen plant with the default gains: Table 4's numbers read as
// m^2 (Eq. 54) and, the strict reading, as metres of RMS; the proposed controller at least as
// accurate as the best baseline.
TEST(Controllers, PaperSpiralMeetsTable4WithDefaultGains) {
  const ArmModel nominal = ScaleInertia(Arm(), 1.5);
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  // 4 s (the 8 s run is armlab run's CI check on the Bullet plant), 10 N step at 2 s along -z
  // of the base.
  testing::SimOptions so;
  so.duration = 4.0;
  SpiralParams sp;
  sp.duration = so.duration;
  const JointTrajectory tr = SampleIk(Arm(), SpiralPath(sp), 1e-3, testing::SpiralSeed(Arm()), o);
  std::map<std::string, testing::SimResult> res;
  const testing::RefFn ref = [&](double t, JointReference* r) { tr.At(t, r); };
  for (const std::string name : {"rbf_ndo", "rbf_ndo prior 1", "smc_ndo"}) {
    auto c = Make(name.substr(0, 7), nominal);
    if (name == "rbf_ndo prior 1") {
      for (auto& p : c->Params()) {
        if (p.name == "prior") *p.value = 1;
      }
    }
    GiveRegion(c.get(), ref, so.duration);
    testing::ArmSim sim(Arm(), so);
    res[name] = sim.Run(*c, ref);
    ASSERT_FALSE(res[name].diverged) << name;
  }
  const Eigen::Vector3d table4(5.01e-5, 4.45e-5, 1.39e-5);
  const auto& p = res["rbf_ndo"];
  const auto& p1 = res["rbf_ndo prior 1"];
  const auto& b = res["smc_ndo"];
  std::printf(
      "rbf_ndo (model-free) mse %.3e %.3e %.3e m^2, rms %.3e %.3e %.3e m; prior 1 rms "
      "%.3e %.3e %.3e; smc_ndo rms %.3e %.3e %.3e\n",
      p.mse.x(), p.mse.y(), p.mse.z(), p.rms.x(), p.rms.y(), p.rms.z(), p1.rms.x(), p1.rms.y(),
      p1.rms.z(), b.rms.x(), b.rms.y(), b.rms.z());
  for (int a = 0; a < 3; ++a) {
    EXPECT_LE(p.mse[a], table4[a]) << "axis " << a;
    EXPECT_LE(p.rms[a], table4[a]) << "axis " << a;
    // The project's variant (nominal model + networks) at least as accurate as SMC + NDO.
    EXPECT_LE(p1.rms[a], 1.02 * b.rms[a]) << "axis " << a;
  }
}

// Every controller has the observer and honours ndo_on: switching it changes the run. On the
// three that use it by default the observer removes most of the error (friction, tau_d and the
// +50 % model error are what it estimates). Measured joint RMS (1-4), 1 s of the sines, on /
// off: smc_ndo 1.3e-4 / 1.4e-2, pd_ndo 1.6e-4 / 1.4e-2 rad; fa_smc and ctc (off by default)
// gain x6 and x100 from it. rbf_ndo (model-free, prior 0) 8.2e-4 / 3.6e-3 rad, x4.4: without
// the observer its networks (F_hat among them) learn part of what the observer would take.
TEST(Controllers, NdoOnSwitchesTheObserverOnEveryController) {
  const ArmModel nominal = ScaleInertia(Arm(), 1.5);
  testing::SimOptions so;
  so.duration = 1.0;
  so.force = 0;
  for (const auto& name : ControllerNames()) {
    double rms[2] = {0, 0};
    for (int on = 0; on < 2; ++on) {
      auto c = Make(name, nominal);
      bool found = false;
      for (auto& p : c->Params()) {
        if (p.name == "ndo_on") *p.value = on, found = true;
      }
      ASSERT_TRUE(found) << name;
      testing::ArmSim sim(Arm(), so);
      const auto r = sim.Run(*c, Sines());
      ASSERT_FALSE(r.diverged) << name << " ndo_on = " << on;
      rms[on] = r.joint_rms.head(4).maxCoeff();
    }
    std::printf("%-9s joint rms (1-4) ndo_on = 1: %.3e rad, 0: %.3e rad (x%.1f)\n", name.c_str(),
                rms[1], rms[0], rms[0] / rms[1]);
    EXPECT_GT(std::abs(rms[0] - rms[1]), 0.01 * rms[1]) << name;
    if (name == "smc_ndo" || name == "pd_ndo") {
      EXPECT_GT(rms[0], 5 * rms[1]) << name;
    }
    if (name == "rbf_ndo") {
      EXPECT_GT(rms[0], 3 * rms[1]) << name;
    }
  }
}

// The paper's literal gains (F = 100, sign(r), unscaled) at 1 kHz: pinned as measured.
TEST(Controllers, PaperGainSetDivergesAt1kHz) {
  const ArmModel nominal = ScaleInertia(Arm(), 1.5);
  testing::SimOptions so;
  so.duration = 0.5;
  auto c = Make("rbf_ndo", nominal, "paper");
  testing::ArmSim sim(Arm(), so);
  const auto r = sim.Run(*c, Sines());
  EXPECT_TRUE(r.diverged);
  EXPECT_LT(r.t_end, 0.1);
}

TEST(Controllers, FactoryNamesAndErrors) {
  for (const std::string set : {"default", "paper"}) {
    for (const auto& name : ControllerNames()) {
      auto c = MakeController(name, Arm(), set);
      EXPECT_EQ(c->Name(), name);
      EXPECT_FALSE(c->Params().empty());
      for (auto& p : c->Params()) {  // every default lies on its slider
        EXPECT_GE(*p.value, p.min) << name << " " << set << " " << p.name;
        EXPECT_LE(*p.value, p.max) << name << " " << set << " " << p.name;
        // A log slider never spans a negative minimum (ImGui's handles a zero one).
        EXPECT_FALSE(p.log_scale && p.min < 0) << p.name;
        // The declaration is complete (control/param.h): a choice names each of its values, a
        // switch is 0/1, a count has whole bounds, every gain has a group and a help text.
        if (p.kind == ParamKind::kEnum) {
          EXPECT_EQ(p.choices.size(), static_cast<size_t>(p.max) + 1) << p.name;
        }
        if (p.kind == ParamKind::kBool) {
          EXPECT_TRUE(p.min == 0 && p.max == 1) << p.name;
        }
        if (p.kind == ParamKind::kInt) {
          EXPECT_EQ(p.min, std::round(p.min)) << p.name;
        }
        EXPECT_NE(p.group, ParamGroup::kOther) << p.name;
        EXPECT_FALSE(p.help.empty()) << p.name;
      }
    }
  }
  EXPECT_THROW(MakeController("pid", Arm()), std::invalid_argument);
  EXPECT_THROW(MakeController("rbf_ndo", Arm(), "fast"), std::invalid_argument);
}

// Measured::kinematics (the plant's FK at q, shared by the session) gives every controller the
// same torques, bit for bit, as its own FK pass on its scaled nominal model.
TEST(Controllers, SharedKinematicsGiveTheSameTorques) {
  const ArmModel nominal = ScaleInertia(Arm(), 1.5);
  const testing::RefFn ref = Sines();
  ArmData fk(Arm());
  for (const auto& name : ControllerNames()) {
    auto own = Make(name, nominal), shared = Make(name, nominal);
    const int n = Arm().dof();
    Measured x;
    JointReference r;
    double worst = 0.0;
    for (int k = 0; k < 300; ++k) {
      const double t = 1e-3 * k;
      ref(t, &r);
      x.t = t;
      x.q = r.q + Eigen::VectorXd::Constant(n, 1e-3 * std::sin(7.0 * t));
      x.qd = r.qd;
      if (k == 0) {
        own->Reset(x.q, x.qd);
        shared->Reset(x.q, x.qd);
      }
      x.kinematics = nullptr;
      const Eigen::VectorXd a = own->Update(x, r, 1e-3);
      ForwardKinematics(Arm(), fk, x.q);
      x.kinematics = &fk;
      const Eigen::VectorXd& b = shared->Update(x, r, 1e-3);
      worst = std::max(worst, (a - b).cwiseAbs().maxCoeff());
    }
    EXPECT_EQ(worst, 0.0) << name;
  }
}

// Params() points into the live gains: a change between Updates takes effect.
TEST(Controllers, ParamsEditLiveGains) {
  auto c = MakeController("smc_ndo", Arm());
  const int n = Arm().dof();
  const Eigen::VectorXd q0 = testing::SpiralSeed(Arm());
  c->Reset(q0, Eigen::VectorXd::Zero(n));
  Measured x{0, q0, Eigen::VectorXd::Zero(n)};
  JointReference ref{q0 + Eigen::VectorXd::Constant(n, 0.01), Eigen::VectorXd::Zero(n),
                     Eigen::VectorXd::Zero(n)};
  const Eigen::VectorXd t1 = c->Update(x, ref, 1e-3);
  for (auto& p : c->Params()) {
    EXPECT_GE(*p.value, p.min) << p.name;
    EXPECT_LE(*p.value, p.max) << p.name;
    if (p.name == "kv") *p.value *= 2;
  }
  c->Reset(q0, Eigen::VectorXd::Zero(n));
  const Eigen::VectorXd t2 = c->Update(x, ref, 1e-3);
  EXPECT_GT((t2 - t1).norm(), 1e-6);
}

}  // namespace
}  // namespace armlab::control

namespace armlab::control {
namespace {

// control/README's idiom: the nominal model a temporary. The controller owns its copy, so
// the first Update after the temporary is gone reads valid memory (ASan checks it) and
// gives the same torque as a controller made from a model that lives on.
TEST(Controllers, TemporaryNominalModelIsOwned) {
  const ArmModel nominal = ScaleInertia(testing::Arm(), 1.5);
  for (const std::string& name : ControllerNames()) {
    auto from_temporary = MakeController(name, ScaleInertia(testing::Arm(), 1.5));
    auto from_lvalue = MakeController(name, nominal);
    const Eigen::VectorXd q0 = testing::SpiralSeed(testing::Arm());
    const Eigen::VectorXd z = Eigen::VectorXd::Zero(q0.size());
    from_temporary->Reset(q0, z);
    from_lvalue->Reset(q0, z);
    const JointReference ref{q0 + 0.01 * Eigen::VectorXd::Ones(q0.size()), z, z};
    const Measured x{0.0, q0, z};
    const Eigen::VectorXd a = from_temporary->Update(x, ref, 1e-3);
    const Eigen::VectorXd b = from_lvalue->Update(x, ref, 1e-3);
    EXPECT_TRUE(a.allFinite()) << name;
    EXPECT_EQ(a, b) << name;
  }
}

}  // namespace
}  // namespace armlab::control
