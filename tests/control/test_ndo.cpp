#include <gtest/gtest.h>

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
  so.duration = 1.0;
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
  EXPECT_LT(r.joint_rms.maxCoeff(), 9e-4);  // measured 5.9e-4 rad
}

}  // namespace
}  // namespace armlab::control
