#include <gtest/gtest.h>

#include <Eigen/Jacobi>
#include <cmath>
#include <cstdio>

#include "control/controller.h"
#include "control/disturbance_observer.h"
#include "test_util.h"
#include "tests/common/arm_sim.h"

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

// The exact NDO as it was before the warm start: a cold cyclic Jacobi with Eigen's rotations
// every tick, E = V diag(exp(-c dt / d)) V^T (the reference of the test below).
struct ColdEigenNdo {
  Eigen::VectorXd rho_hat, qd_prev;
  bool first = true;
  void Update(const Eigen::MatrixXd& M, const Eigen::VectorXd& h, const Eigen::VectorXd& qd,
              const Eigen::VectorXd& tau_prev, double c, double dt) {
    if (first) {
      first = false;
      qd_prev = qd;
      rho_hat = Eigen::VectorXd::Zero(qd.size());
      return;
    }
    const int n = static_cast<int>(M.rows());
    const Eigen::VectorXd rho_bar = M * (qd - qd_prev) / dt + h - tau_prev;
    Eigen::MatrixXd A = M, V = Eigen::MatrixXd::Identity(n, n);
    const double scale = A.diagonal().cwiseAbs().maxCoeff();
    for (int sweep = 0; sweep < 50; ++sweep) {
      double off = 0;
      for (int p = 0; p < n; ++p)
        for (int q = p + 1; q < n; ++q) off = std::max(off, std::abs(A(p, q)));
      if (off <= 1e-18 * scale) break;
      for (int p = 0; p < n; ++p) {
        for (int q = p + 1; q < n; ++q) {
          Eigen::JacobiRotation<double> J;
          if (!J.makeJacobi(A, p, q)) continue;
          A.applyOnTheLeft(p, q, J.adjoint());
          A.applyOnTheRight(p, q, J);
          V.applyOnTheRight(p, q, J);
        }
      }
    }
    const Eigen::VectorXd e = (-c * dt * A.diagonal().array().inverse()).exp().matrix();
    const Eigen::MatrixXd E = V * e.asDiagonal() * V.transpose();
    rho_hat = rho_bar + E * (rho_hat - rho_bar);
    qd_prev = qd;
  }
};

// The warm-started Jacobi of the exact NDO (and its own cold start) against the previous
// implementation, along a fast swing of every joint (M changes every tick), past several
// periodic cold restarts.
TEST(Ndo, WarmStartedEigenMatchesThePreviousExactNdoTo1e12) {
  const ArmModel& m = Arm();
  const int n = m.dof();
  ArmData d(m);
  DisturbanceObserver warm, cold;
  for (DisturbanceObserver* o : {&warm, &cold}) {
    o->Resize(n);
    o->Reset(Eigen::VectorXd::Zero(n));
  }
  cold.set_warm_start(false);
  ColdEigenNdo ref;
  const Eigen::VectorXd q0 = testing::SpiralSeed(m);
  const double dt = 1e-3;
  double worst_warm = 0.0, worst_cold = 0.0, scale = 0.0;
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
    const auto kExact = DisturbanceObserver::Method::kExact;
    const Eigen::VectorXd& a = warm.Update(M, h, qd, tau, 60, dt, kExact);
    const Eigen::VectorXd& b = cold.Update(M, h, qd, tau, 60, dt, kExact);
    ref.Update(M, h, qd, tau, 60, dt);
    worst_warm = std::max(worst_warm, (a - ref.rho_hat).cwiseAbs().maxCoeff());
    worst_cold = std::max(worst_cold, (b - ref.rho_hat).cwiseAbs().maxCoeff());
    scale = std::max(scale, ref.rho_hat.cwiseAbs().maxCoeff());
  }
  std::printf("against the previous exact NDO: warm %.2e, cold %.2e N m (|rho_hat| up to %.2f)\n",
              worst_warm, worst_cold, scale);
  EXPECT_GT(scale, 0.1);
  EXPECT_LE(worst_warm, 1e-12 * std::max(1.0, scale));
  EXPECT_LE(worst_cold, 1e-12 * std::max(1.0, scale));
}

}  // namespace
}  // namespace armlab::control
