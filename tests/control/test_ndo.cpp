#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "arm_sim.h"
#include "control/controllers.h"
#include "control/disturbance_observer.h"
#include "test_util.h"

namespace armlab::control {
namespace {

using testing::Arm;

// The nominal M, h = C qd + G at a pose, arm at rest, constant torque: the observer sees a
// constant rho = h - tau (Eq. 45 with qdd = 0).
struct Static {
  Eigen::MatrixXd M;
  Eigen::VectorXd h, qd, tau;
  Static() {
    const ArmModel& m = Arm();
    ArmData d(m);
    const Eigen::VectorXd q = testing::SpiralSeed(m);
    M = MassMatrix(m, d, q);
    h = GravityTorques(m, d, q);
    qd = Eigen::VectorXd::Zero(m.dof());
    tau = h - Eigen::VectorXd::LinSpaced(m.dof(), 0.5, -0.5);  // rho = (0.5 .. -0.5)
  }
};

TEST(Ndo, ExactDiscretizationIsStableAtC60On1kHzWithTheLightWrist) {
  Static s;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(s.M);
  // The premise (paper-notes): forward Euler's c dt lambda_max(M^-1) is far above 2.
  EXPECT_GT(60 * 1e-3 / eig.eigenvalues().minCoeff(), 2.0);
  DisturbanceObserver exact, euler;
  exact.Resize(Arm().dof());
  euler.Resize(Arm().dof());
  exact.Reset(s.qd);
  euler.Reset(s.qd);
  const Eigen::VectorXd rho = s.h - s.tau;
  double euler_max = 0;
  for (int k = 0; k < 2000; ++k) {
    exact.Update(s.M, s.h, s.qd, s.tau, 60, 1e-3, DisturbanceObserver::Method::kExact);
    euler.Update(s.M, s.h, s.qd, s.tau, 60, 1e-3, DisturbanceObserver::Method::kEuler);
    euler_max = std::max(euler_max, euler.rho_hat().cwiseAbs().maxCoeff());
    ASSERT_LE(exact.rho_hat().cwiseAbs().maxCoeff(), 1.0) << "step " << k;
  }
  EXPECT_LT((exact.rho_hat() - rho).norm(), 1e-9);
  EXPECT_FALSE(euler_max < 1e6) << "forward Euler on Eq. 50 was expected to diverge";
}

TEST(Ndo, ConvergesForEveryGainOfFig10) {
  Static s;
  const Eigen::VectorXd rho = s.h - s.tau;
  for (double c : {10.0, 20.0, 60.0, 100.0, 120.0}) {
    DisturbanceObserver o;
    o.Resize(Arm().dof());
    o.Reset(s.qd);
    for (int k = 0; k < 5000; ++k)
      o.Update(s.M, s.h, s.qd, s.tau, c, 1e-3, DisturbanceObserver::Method::kExact);
    EXPECT_LT((o.rho_hat() - rho).norm(), 1e-6) << "c = " << c;
  }
}

// Closed loop on the exact model (nominal = plant), a constant joint disturbance and no
// friction: the estimate converges to the disturbance while the arm holds its pose.
TEST(Ndo, EstimateConvergesToAConstantDisturbanceInClosedLoop) {
  const ArmModel& m = Arm();
  testing::SimOptions so;
  so.duration = 0.5;
  so.coulomb = so.viscous = so.dist_amp = so.force = 0;
  so.dist_const = Eigen::VectorXd::LinSpaced(m.dof(), 0.3, -0.2);
  testing::ArmSim sim(m, so);
  auto c = MakeController("smc_ndo", m);
  const Eigen::VectorXd q0 = testing::SpiralSeed(m);
  const auto r = sim.Run(*c, [&](double, JointReference* ref) {
    ref->q = q0;
    ref->qd.setZero();
    ref->qdd.setZero();
  });
  ASSERT_FALSE(r.diverged);
  EXPECT_LT((c->diagnostics().rho_hat - so.dist_const).cwiseAbs().maxCoeff(), 1e-6)
      << c->diagnostics().rho_hat.transpose();
  std::printf("joint rms %.3e rad (start-up transient)\n", r.joint_rms.maxCoeff());
  EXPECT_LT(r.joint_rms.maxCoeff(), 1.2e-3);  // measured 8.3e-4 rad over 0.5 s
}

// The warm-started Jacobi of the exact NDO against a cold start every tick, along a fast swing
// of every joint (M changes every tick), past several periodic cold restarts.
TEST(Ndo, WarmStartedEigenMatchesColdStartTo1e12) {
  const ArmModel& m = Arm();
  const int n = m.dof();
  ArmData d(m);
  DisturbanceObserver warm, cold;
  for (DisturbanceObserver* o : {&warm, &cold}) {
    o->Resize(n);
    o->Reset(Eigen::VectorXd::Zero(n));
  }
  cold.set_warm_start(false);
  const Eigen::VectorXd q0 = testing::SpiralSeed(m);
  const double dt = 1e-3;
  double worst = 0.0, scale = 0.0;
  const int ticks = 3 * DisturbanceObserver::kColdEvery + 500;
  for (int k = 0; k < ticks; ++k) {
    const double t = k * dt;
    Eigen::VectorXd q(n), qd(n), tau(n);
    for (int j = 0; j < n; ++j) {
      const double w = 2.0 + 0.7 * j;
      q[j] = q0[j] + 0.8 * std::sin(w * t);
      qd[j] = 0.8 * w * std::cos(w * t);
      tau[j] = 3.0 * std::sin(1.3 * t + j);
    }
    const Eigen::MatrixXd M = MassMatrix(m, d, q);
    Eigen::VectorXd h = CoriolisMatrix(m, d, q, qd) * qd;
    h += GravityTorques(m, d, q);
    const Eigen::VectorXd& a =
        warm.Update(M, h, qd, tau, 60, dt, DisturbanceObserver::Method::kExact);
    const Eigen::VectorXd& b =
        cold.Update(M, h, qd, tau, 60, dt, DisturbanceObserver::Method::kExact);
    worst = std::max(worst, (a - b).cwiseAbs().maxCoeff());
    scale = std::max(scale, b.cwiseAbs().maxCoeff());
  }
  std::printf("warm vs cold Jacobi: max |rho_hat difference| %.2e N m (|rho_hat| up to %.2f)\n",
              worst, scale);
  EXPECT_GT(scale, 0.1);
  EXPECT_LE(worst, 1e-12 * std::max(1.0, scale));
}

}  // namespace
}  // namespace armlab::control
