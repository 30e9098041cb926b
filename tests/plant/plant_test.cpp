// The Bullet plant against the analytic model (engine/model/dynamics.h): frames, inertia, forward
// dynamics, free motion over 1 s, gravity hold, tip wrench, friction and disturbance bookkeeping.
// Measured figures are printed ("[measured]") and the tolerances sit a little above them.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "engine/plant/bullet_plant.h"
#include "plant_test_util.h"

namespace armlab {
namespace {

using test::AssetModel;
using test::SmallModel;

Eigen::VectorXd RandomVector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

class BothModels : public ::testing::TestWithParam<int> {
 protected:
  ArmModel Model() const { return GetParam() == 0 ? AssetModel() : SmallModel(); }
  const char* Name() const { return GetParam() == 0 ? "r7f_arm" : "small"; }
};

INSTANTIATE_TEST_SUITE_P(Plant, BothModels, ::testing::Values(0, 1),
                         [](const ::testing::TestParamInfo<int>& p) {
                           return p.param == 0 ? "R7f" : "Small";
                         });

TEST_P(BothModels, BodyPosesMatchForwardKinematics) {
  const ArmModel model = Model();
  ArmData data(model);
  BulletPlant plant(model);
  std::mt19937 rng(7);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = RandomVector(rng, model.dof(), -2.0, 2.0);
    plant.Reset(q);
    ForwardKinematics(model, data, q);
    for (int b = 0; b < model.dof(); ++b) {
      const Eigen::Isometry3d T = plant.BodyPose(b);
      worst = std::max(worst, (T.matrix() - data.oMb[b].matrix()).cwiseAbs().maxCoeff());
    }
    worst =
        std::max(worst, (plant.FramePose(-1).matrix() - data.oMtip.matrix()).cwiseAbs().maxCoeff());
  }
  std::printf("[measured] %s: max |T_bullet - T_fk| = %.2e\n", Name(), worst);
  EXPECT_LT(worst, 1e-12);
}

TEST_P(BothModels, MassMatrixAndForwardDynamicsMatchModel) {
  const ArmModel model = Model();
  ArmData data(model);
  BulletPlant plant(model);
  std::mt19937 rng(11);
  double worst_M = 0.0, worst_qdd = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    const int n = model.dof();
    const Eigen::VectorXd q = RandomVector(rng, n, -2.0, 2.0);
    const Eigen::VectorXd qd = RandomVector(rng, n, -3.0, 3.0);
    const Eigen::VectorXd tau = RandomVector(rng, n, -1.0, 1.0);
    Eigen::MatrixXd Mb;
    plant.MassMatrix(q, Mb);
    const Eigen::MatrixXd& M = MassMatrix(model, data, q);
    worst_M = std::max(worst_M, (Mb - M).norm() / M.norm());
    Eigen::VectorXd qdd_b;
    plant.ForwardDynamics(q, qd, tau, qdd_b);
    const Eigen::VectorXd qdd = ForwardDynamics(model, data, q, qd, tau);
    worst_qdd = std::max(worst_qdd, (qdd_b - qdd).norm() / (1.0 + qdd.norm()));
  }
  std::printf("[measured] %s: rel |M_bullet - M| = %.2e, rel |qdd_bullet - qdd| = %.2e\n", Name(),
              worst_M, worst_qdd);
  EXPECT_LT(worst_M, 1e-11);
  EXPECT_LT(worst_qdd, 1e-9);
}

// Reference for a 1 s free motion (zero torque, no friction): RK4 on the analytic model at
// 0.1 ms (its own error is 1e4 times smaller than at 1 ms), sampled every 1 ms.
std::vector<Eigen::VectorXd> FreeMotionReference(const ArmModel& model, const Eigen::VectorXd& q0) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  return test::ReferenceRk4(model, q0, zero, zero, 1e-4, 10000, 10);
}

// Largest joint difference between the plant at dt = 1 ms and that reference.
double FreeMotionError(const ArmModel& model, const std::vector<Eigen::VectorXd>& ref,
                       Integrator integrator, int substeps) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  PlantOptions o;
  o.integrator = integrator;
  o.substeps = substeps;
  BulletPlant plant(model, o);
  plant.Reset(ref[0]);
  double worst = 0.0;
  for (int k = 1; k <= 1000; ++k) {
    EXPECT_TRUE(plant.Step(zero));
    worst = std::max(worst, (plant.state().q - ref[k]).cwiseAbs().maxCoeff());
  }
  return worst;
}

// q_rest: an equilibrium G(q) = 0. The plant settles under viscous friction (the hanging pose
// of the R7F arm), then Newton steps on G(q) = 0 (finite-difference stiffness, minimum-norm
// solve: the last joint carries no gravity). The small model has no stable rest: the potential
// is linear in its prismatic joint's position, so every equilibrium is a saddle and the settle
// slides away (85 m in 8 s). On a chain with a prismatic joint Newton starts from the release
// pose instead and finds the equilibrium near it, from which the motion drifts slowly.
Eigen::VectorXd RestPose(const ArmModel& model) {
  const int n = model.dof();
  BulletPlant plant(model);
  plant.SetFriction(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Constant(n, 0.2));
  const Eigen::VectorXd release = Eigen::VectorXd::Constant(n, 0.3);
  plant.Reset(release);
  for (int k = 0; k < 8000; ++k) plant.Step(Eigen::VectorXd::Zero(n));
  bool prismatic = false;
  for (const auto& j : model.joints) prismatic |= j.type == JointType::kPrismatic;
  Eigen::VectorXd q = prismatic ? release : plant.state().q;
  ArmData data(model);
  for (int it = 0; it < 8; ++it) {
    const Eigen::VectorXd G = GravityTorques(model, data, q);
    Eigen::MatrixXd K(n, n);
    for (int j = 0; j < n; ++j) {
      Eigen::VectorXd qp = q;
      qp[j] += 1e-6;
      K.col(j) = (GravityTorques(model, data, qp) - G) / 1e-6;
    }
    q -= K.completeOrthogonalDecomposition().solve(G);
  }
  EXPECT_LT(GravityTorques(model, data, q).norm(), 1e-9);
  return q;
}

TEST(PlantAccuracy, FreeMotionAgainstAnalyticRk4) {
  // Violent: released from q = 0.3 rad on every joint (the arm swings through); gentle: 0.1 rad
  // around the hanging rest pose. Tolerances: about twice the measured figure.
  struct Case {
    double rk4_violent, rk4_gentle, euler_violent, euler_gentle;
  };
  const Case tol[2] = {{2.5e-7, 2e-9, 0.6, 1.2e-2}, {1e-9, 2e-10, 1.2e-2, 5e-3}};
  for (int model_index = 0; model_index < 2; ++model_index) {
    const ArmModel model = model_index == 0 ? AssetModel() : SmallModel();
    const char* name = model_index == 0 ? "r7f_arm" : "small";
    const int n = model.dof();
    const Eigen::VectorXd q_violent = Eigen::VectorXd::Constant(n, 0.3);
    const Eigen::VectorXd q_gentle = RestPose(model) + Eigen::VectorXd::Constant(n, 0.1);
    const auto ref_violent = FreeMotionReference(model, q_violent);
    const auto ref_gentle = FreeMotionReference(model, q_gentle);
    const double rk4_violent = FreeMotionError(model, ref_violent, Integrator::kRK4, 1);
    const double rk4_gentle = FreeMotionError(model, ref_gentle, Integrator::kRK4, 1);
    const double eul_violent =
        FreeMotionError(model, ref_violent, Integrator::kSemiImplicitEuler, 1);
    const double eul_gentle = FreeMotionError(model, ref_gentle, Integrator::kSemiImplicitEuler, 1);
    std::printf(
        "[measured] %s max|q - q_ref| over 1 s at dt 1 ms: RK4 violent %.2e gentle %.2e; "
        "Euler violent %.2e gentle %.2e\n",
        name, rk4_violent, rk4_gentle, eul_violent, eul_gentle);
    EXPECT_LT(rk4_violent, tol[model_index].rk4_violent);
    EXPECT_LT(rk4_gentle, tol[model_index].rk4_gentle);
    EXPECT_LT(eul_violent, tol[model_index].euler_violent);
    EXPECT_LT(eul_gentle, tol[model_index].euler_gentle);
  }
}

TEST(PlantAccuracy, SubstepsConvergeToReference) {
  const ArmModel model = AssetModel();
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(model.dof(), 0.3);
  const auto ref = FreeMotionReference(model, q0);
  const double euler1 = FreeMotionError(model, ref, Integrator::kSemiImplicitEuler, 1);
  const double euler10 = FreeMotionError(model, ref, Integrator::kSemiImplicitEuler, 10);
  const double rk4_2 = FreeMotionError(model, ref, Integrator::kRK4, 2);

  std::printf("[measured] r7f_arm violent: Euler x1 %.2e, Euler x10 substeps %.2e, RK4 x2 %.2e\n",
              euler1, euler10, rk4_2);
  EXPECT_LT(euler10, 0.2 * euler1);  // first order: ~10x smaller
  EXPECT_LT(rk4_2, 2e-8);            // fourth order: ~16x smaller than RK4 x1
}

// Bullet's own RK4 (btMultiBodyDynamicsWorld with useRK4Integration) and ours over Bullet's ABA
// are the same scheme: same trajectory to round-off, with friction and a tip force too.
TEST(PlantAccuracy, BulletWorldRk4AgreesWithOurs) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  PlantOptions o;
  BulletPlant ours(model, o);
  o.integrator = Integrator::kBulletWorldRK4;
  BulletPlant theirs(model, o);
  for (BulletPlant* p : {&ours, &theirs}) {
    p->SetFriction(Eigen::VectorXd::Constant(n, 0.05), Eigen::VectorXd::Constant(n, 0.01));
    p->SetFrameWrench(-1, Eigen::Vector3d(1.0, 0.0, -2.0));
    p->Reset(Eigen::VectorXd::Constant(n, 0.3));
  }
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const Eigen::VectorXd tau = Eigen::VectorXd::Constant(n, 0.02 * std::sin(0.01 * k));
    ASSERT_TRUE(ours.Step(tau));
    ASSERT_TRUE(theirs.Step(tau));
    worst = std::max(worst, (ours.state().q - theirs.state().q).cwiseAbs().maxCoeff());
  }
  std::printf("[measured] Bullet's RK4 vs ours over 1 s: max |dq| = %.2e\n", worst);
  EXPECT_LT(worst, 1e-10);
}

// Gravity compensation from the analytic model, G(q) at the current q every step: the arm
// must float where it is.
TEST_P(BothModels, GravityTorqueHoldsTheArmStill) {
  const ArmModel model = Model();
  ArmData data(model);
  BulletPlant plant(model);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(model.dof(), 0.4);
  plant.Reset(q0);
  for (int k = 0; k < 10000; ++k) {
    ASSERT_TRUE(plant.Step(GravityTorques(model, data, plant.state().q)));
  }
  const double drift = (plant.state().q - q0).cwiseAbs().maxCoeff();
  std::printf("[measured] %s: drift under tau = G(q) over 10 s = %.2e\n", Name(), drift);
  EXPECT_LT(drift, 1e-9);
}

// A constant wrench at the tip: the plant reports J^T F and tau = G - J^T F holds the arm.
TEST_P(BothModels, TipWrenchGivesJacobianTransposeTorques) {
  const ArmModel model = Model();
  ArmData data(model);
  BulletPlant plant(model);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(model.dof(), -0.5);
  const Eigen::Vector3d F(3.0, -10.0, 4.0), T(0.2, 0.1, -0.3);
  ASSERT_TRUE(plant.SetFrameWrench(-1, F, T));
  plant.Reset(q0);
  Vector6d wrench;
  wrench << F, T;
  const Eigen::VectorXd JtF0 = FrameJacobian(model, data, q0).transpose() * wrench;
  ASSERT_TRUE(plant.Step(GravityTorques(model, data, q0) - JtF0));
  EXPECT_LT((plant.state().tau_ext - JtF0).cwiseAbs().maxCoeff(), 1e-12);
  for (int k = 1; k < 1000; ++k) {
    const Eigen::VectorXd& q = plant.state().q;
    const Eigen::VectorXd JtF = FrameJacobian(model, data, q).transpose() * wrench;
    ASSERT_TRUE(plant.Step(GravityTorques(model, data, q) - JtF));
  }
  const double drift = (plant.state().q - q0).cwiseAbs().maxCoeff();
  std::printf("[measured] %s: drift under tau = G - J^T F over 1 s = %.2e\n", Name(), drift);
  EXPECT_LT(drift, 1e-9);
  // Without compensation the same wrench moves the arm; clearing it stops the report.
  plant.ClearExternalWrenches();
  ASSERT_TRUE(plant.Step(GravityTorques(model, data, plant.state().q)));
  EXPECT_EQ(plant.state().tau_ext.cwiseAbs().maxCoeff(), 0.0);
}

// A wrench on an inner body at an arbitrary point, against J_point^T F computed from a model
// frame placed at that point.
TEST(PlantWrench, BodyWrenchAtPointMatchesPointJacobian) {
  ArmModel model = SmallModel();
  const int body = 1;
  const Eigen::Vector3d point(0.02, -0.05, 0.07);
  Frame f;
  f.name = "probe";
  f.body = body;
  f.placement = Eigen::Isometry3d::Identity();
  f.placement.translation() = point;
  model.frames.push_back(f);
  const int probe = static_cast<int>(model.frames.size()) - 1;
  ArmData data(model);
  BulletPlant plant(model);
  const Eigen::VectorXd q = (Eigen::VectorXd(3) << 0.3, 0.05, -1.2).finished();
  plant.Reset(q);
  const Eigen::Vector3d F(-2.0, 1.0, 5.0), T(0.0, 0.4, 0.1);
  ASSERT_TRUE(plant.SetExternalWrench(body, F, T, point));
  ASSERT_TRUE(plant.Step(Eigen::VectorXd::Zero(3)));
  Vector6d wrench;
  wrench << F, T;
  const Eigen::VectorXd expected = FrameJacobian(model, data, q, probe).transpose() * wrench;
  EXPECT_LT((plant.state().tau_ext - expected).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_EQ(plant.state().tau_ext[2], 0.0);  // the outer joint does not carry it
  EXPECT_FALSE(plant.SetExternalWrench(7, F, T, point));
}

// rho = tau_d + J^T F - F(qd) is what the dynamics saw: a plant driven with tau and
// disturbances moves exactly like a clean plant driven with tau + rho.
TEST(PlantDisturbance, RhoIsTheAppliedLumpedDisturbance) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  ArmData data(model);
  // Euler: the friction solve's velocity is the step's end velocity, so the friction law can be
  // checked exactly; the bookkeeping is the same for RK4 (checked in the replay below).
  PlantOptions euler;
  euler.integrator = Integrator::kSemiImplicitEuler;
  BulletPlant disturbed(model, euler), clean(model);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(n, 0.2);
  disturbed.Reset(q0);
  clean.Reset(q0);
  disturbed.SetFriction(Eigen::VectorXd::Constant(n, 0.05), Eigen::VectorXd::Constant(n, 0.01));
  disturbed.SetFrameWrench(-1, Eigen::Vector3d(0.0, 0.0, -2.0));
  double worst_identity = 0.0, worst_sliding = 0.0, worst_track = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = disturbed.state().t;
    const Eigen::VectorXd tau_d = Eigen::VectorXd::Constant(n, 0.08 * std::sin(t));
    ASSERT_TRUE(disturbed.SetJointDisturbance(tau_d));
    const Eigen::VectorXd tau = GravityTorques(model, data, disturbed.state().q) * 0.9;
    ASSERT_TRUE(disturbed.Step(tau));
    const PlantState& s = disturbed.state();
    worst_identity = std::max(worst_identity,
                              (s.rho - (s.tau_d + s.tau_ext - s.friction)).cwiseAbs().maxCoeff());
    EXPECT_EQ((s.tau_d - tau_d).cwiseAbs().maxCoeff(), 0.0);
    for (int j = 0; j < n; ++j) {
      if (std::abs(s.qd[j]) > 1e-9) {  // sliding: F = Fc sign(qd) + Fv qd at the step's end
        const double F = 0.05 * (s.qd[j] > 0 ? 1.0 : -1.0) + 0.01 * s.qd[j];
        worst_sliding = std::max(worst_sliding, std::abs(s.friction[j] - F));
      } else {  // sticking: |F| within the Coulomb bound
        EXPECT_LE(std::abs(s.friction[j]), 0.05 + 1e-12);
      }
    }
  }
  // Replay (default RK4): each step of the disturbed plant, redone from the same state on a
  // plant without friction or wrench and with the reported rho as its joint torque disturbance,
  // lands on the same state.
  BulletPlant rk4(model);
  rk4.SetFriction(Eigen::VectorXd::Constant(n, 0.05), Eigen::VectorXd::Constant(n, 0.01));
  rk4.SetFrameWrench(-1, Eigen::Vector3d(0.0, 0.0, -2.0));
  rk4.Reset(q0);
  for (int k = 0; k < 500; ++k) {
    rk4.SetJointDisturbance(Eigen::VectorXd::Constant(n, 0.08 * std::sin(0.001 * k)));
    const Eigen::VectorXd tau = GravityTorques(model, data, rk4.state().q) * 0.9;
    clean.Reset(rk4.state().q, rk4.state().qd);
    ASSERT_TRUE(rk4.Step(tau));
    clean.SetJointDisturbance(rk4.state().rho);
    ASSERT_TRUE(clean.Step(tau));
    worst_track =
        std::max(worst_track, (clean.state().q - rk4.state().q).cwiseAbs().maxCoeff() +
                                  (clean.state().qd - rk4.state().qd).cwiseAbs().maxCoeff());
  }
  std::printf(
      "[measured] rho identity %.2e, sliding friction vs Fc sign(qd) + Fv qd %.2e, one-step "
      "replay with rho %.2e\n",
      worst_identity, worst_sliding, worst_track);
  EXPECT_EQ(worst_identity, 0.0);
  EXPECT_LT(worst_sliding, 1e-12);
  EXPECT_LT(worst_track, 1e-12);
}

// Kinematics() is the model's FK at the plant's current state, and a Step() that reuses it
// (friction, tip wrench and a second, unshared substep) lands bit for bit where one without it
// does; across Reset() it never serves a stale state.
TEST(PlantKinematics, SharedPassIsTheStateAndChangesNothing) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  ArmData data(model);
  PlantOptions two;
  two.substeps = 2;
  BulletPlant shared(model, two), alone(model, two);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(n, 0.3);
  for (BulletPlant* p : {&shared, &alone}) {
    p->SetFriction(Eigen::VectorXd::Constant(n, 0.5), Eigen::VectorXd::Constant(n, 0.2));
    p->SetFrameWrench(-1, Eigen::Vector3d(1.0, 0.0, -3.0));
    p->Reset(q0);
  }
  double worst_fk = 0.0;
  for (int k = 0; k < 300; ++k) {
    if (k == 150) {  // a new state without a step: the next Kinematics() must follow it
      shared.Reset(q0 * 0.5);
      alone.Reset(q0 * 0.5);
    }
    const ArmData& kin = shared.Kinematics();
    worst_fk =
        std::max(worst_fk, (kin.oMtip.matrix() - TipPose(model, data, shared.state().q).matrix())
                               .cwiseAbs()
                               .maxCoeff());
    const Eigen::VectorXd tau = GravityTorques(model, data, alone.state().q) +
                                Eigen::VectorXd::Constant(n, std::sin(0.01 * k));
    ASSERT_TRUE(shared.Step(tau));
    ASSERT_TRUE(alone.Step(tau));
    ASSERT_EQ((shared.state().q - alone.state().q).cwiseAbs().maxCoeff(), 0.0) << "tick " << k;
    ASSERT_EQ((shared.state().qd - alone.state().qd).cwiseAbs().maxCoeff(), 0.0) << "tick " << k;
    ASSERT_EQ((shared.state().tau_ext - alone.state().tau_ext).cwiseAbs().maxCoeff(), 0.0);
  }
  EXPECT_EQ(worst_fk, 0.0);
}

// Coulomb friction holds a joint whose net load stays below Fc: sign(0) is set-valued.
TEST(PlantFriction, CoulombSticksBelowBreakaway) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  ArmData data(model);
  BulletPlant plant(model);
  plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(n, 0.3);
  plant.Reset(q0);
  const Eigen::VectorXd bias = Eigen::VectorXd::Constant(n, 1.5);  // < Fc on every joint
  const Eigen::VectorXd tau = GravityTorques(model, data, q0) + bias;
  for (int k = 0; k < 1000; ++k) ASSERT_TRUE(plant.Step(tau));
  const PlantState& s = plant.state();
  const double drift = (s.q - q0).cwiseAbs().maxCoeff();
  std::printf("[measured] stuck drift over 1 s %.2e; friction %.6f (expected 1.5)\n", drift,
              s.friction[0]);
  EXPECT_LT(drift, 1e-12);
  EXPECT_LT((s.friction - bias).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((s.rho + bias).cwiseAbs().maxCoeff(), 1e-9);
  // Above breakaway on joint 1 only: joint 1 slides, the others may stay stuck.
  Eigen::VectorXd tau2 = tau;
  tau2[0] += 1.0;  // net 2.5 > 2
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(plant.Step(tau2));
  EXPECT_GT(plant.state().qd[0], 1e-4);
  // RK4: the friction law holds at the substep's predicted end velocity, which differs from
  // RK4's end velocity by O(h^2).
  const double slip_error = std::abs(plant.state().friction[0] - (2.0 + 0.8 * plant.state().qd[0]));
  std::printf("[measured] RK4 sliding: |F - (Fc + Fv qd_end)| = %.2e N m\n", slip_error);
  EXPECT_LT(slip_error, 1e-4);
}

// The paper's friction on the light wrist: implicit friction is stable at 1 ms, the explicit
// textbook sign(qd) is not usable there (it chatters at Fc dt / M).
TEST(PlantFriction, PaperFrictionIsStableOnTheWrist) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  ArmData data(model);
  for (CoulombModel cm : {CoulombModel::kStickSlip, CoulombModel::kExplicit}) {
    BulletPlant plant(model);
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
    plant.SetCoulombModel(cm);
    plant.Reset(Eigen::VectorXd::Constant(n, 0.3));
    double max_speed = 0.0;
    bool ok = true;
    for (int k = 0; k < 1000 && ok; ++k) {
      ok = plant.Step(GravityTorques(model, data, plant.state().q));
      max_speed = std::max(max_speed, plant.state().qd.cwiseAbs().maxCoeff());
    }
    std::printf("[measured] %s Coulomb, gravity-compensated arm at rest, 1 s: max |qd| %.2e%s\n",
                cm == CoulombModel::kStickSlip ? "stick-slip" : "explicit", max_speed,
                ok ? "" : " (diverged)");
    if (cm == CoulombModel::kStickSlip) {
      EXPECT_TRUE(ok);
      EXPECT_LT(max_speed, 1e-9);
    }
  }
}

// Viscous-only friction while sliding, against RK4 on the analytic model with the friction
// inside the dynamics: the error of the implicit end-of-step friction.
TEST(PlantFriction, ViscousFrictionAccuracy) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  const Eigen::VectorXd fv = Eigen::VectorXd::Constant(n, 0.01);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd q0 = Eigen::VectorXd::Constant(n, 0.3);
  const auto ref = test::ReferenceRk4(model, q0, zero, zero, 1e-4, 10000, 10, &fv);
  double err[2];
  for (int sub : {1, 10}) {
    BulletPlant plant(model);
    plant.SetFriction(zero, fv);
    plant.SetSubsteps(sub);
    plant.Reset(q0);
    double worst = 0.0;
    for (int k = 1; k <= 1000; ++k) {
      ASSERT_TRUE(plant.Step(zero));
      worst = std::max(worst, (plant.state().q - ref[k]).cwiseAbs().maxCoeff());
    }
    err[sub == 1 ? 0 : 1] = worst;
  }
  std::printf("[measured] viscous friction Fv = 0.01, 1 s fall: max|q - q_ref| x1 %.2e x10 %.2e\n",
              err[0], err[1]);
  EXPECT_LT(err[0], 0.2);  // first order in the friction term: a violent fall is the worst case
  EXPECT_LT(err[1], 0.15 * err[0]);
}

// What matters for the controllers: a tracked motion with the paper's friction (2 sign(qd) +
// 0.8 qd), tau_d = 0.8 sin(t) and a PD + gravity controller at 1 kHz. The default plant against
// the same plant at 20 substeps (first-order convergence: the latter is ~20x closer to the limit).
TEST(PlantAccuracy, TrackedMotionWithPaperFriction) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  ArmData data(model);
  const Eigen::VectorXd q_mid = 0.5 * (model.LowerLimits() + model.UpperLimits());
  const Eigen::MatrixXd& M0 = MassMatrix(model, data, q_mid);
  const Eigen::VectorXd kp = 400.0 * M0.diagonal(), kd = 40.0 * M0.diagonal();
  auto run = [&](int substeps, Integrator integrator, std::vector<Eigen::Vector3d>& tip) {
    PlantOptions o;
    o.substeps = substeps;
    o.integrator = integrator;
    BulletPlant plant(model, o);
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
    plant.Reset(q_mid);
    ArmData d(model);
    for (int k = 0; k < 1500; ++k) {
      const double t = plant.state().t;
      const Eigen::VectorXd q_ref =
          q_mid + Eigen::VectorXd::Constant(n, 0.3 * std::sin(2.0 * M_PI * 0.5 * t));
      const Eigen::VectorXd qd_ref =
          Eigen::VectorXd::Constant(n, 0.3 * M_PI * std::cos(2.0 * M_PI * 0.5 * t));
      const PlantState& s = plant.state();
      Eigen::VectorXd tau = GravityTorques(model, d, s.q);
      tau += kp.cwiseProduct(q_ref - s.q) + kd.cwiseProduct(qd_ref - s.qd);
      plant.SetJointDisturbance(Eigen::VectorXd::Constant(n, 0.8 * std::sin(t)));
      EXPECT_TRUE(plant.Step(tau));
      tip.push_back(TipPose(model, d, plant.state().q).translation());
    }
  };
  std::vector<Eigen::Vector3d> ref, rk4, euler;
  run(20, Integrator::kRK4, ref);
  run(1, Integrator::kRK4, rk4);
  run(1, Integrator::kSemiImplicitEuler, euler);
  double rms_rk4 = 0.0, max_rk4 = 0.0, rms_euler = 0.0;
  for (size_t k = 0; k < ref.size(); ++k) {
    rms_rk4 += (rk4[k] - ref[k]).squaredNorm();
    rms_euler += (euler[k] - ref[k]).squaredNorm();
    max_rk4 = std::max(max_rk4, (rk4[k] - ref[k]).norm());
  }
  rms_rk4 = std::sqrt(rms_rk4 / ref.size());
  rms_euler = std::sqrt(rms_euler / ref.size());
  std::printf(
      "[measured] tracked motion, paper friction: tip error vs 20 substeps: RK4 RMS %.2e m "
      "(max %.2e m), Euler RMS %.2e m\n",
      rms_rk4, max_rk4, rms_euler);
  EXPECT_LT(rms_rk4, 1e-4);
}

TEST(PlantLimits, JointStopsHoldAndReport) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  PlantOptions o;
  o.joint_limits = true;
  BulletPlant plant(model, o);
  const Eigen::VectorXd lo = model.LowerLimits(), hi = model.UpperLimits();
  const Eigen::VectorXd mid = 0.5 * (lo + hi);
  plant.Reset(mid);
  const Eigen::VectorXd push = Eigen::VectorXd::Constant(n, 0.5);
  bool hit = false;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(plant.Step(push));
    const PlantState& s = plant.state();
    for (int j = 0; j < n; ++j) {
      ASSERT_LE(s.q[j], hi[j]);
      ASSERT_GE(s.q[j], lo[j]);
      if (s.at_limit[j]) {
        hit = true;
        if (s.q[j] == hi[j]) {
          EXPECT_LE(s.qd[j], 0.0);
        }
        if (s.q[j] == lo[j]) {
          EXPECT_GE(s.qd[j], 0.0);
        }
      }
    }
  }
  EXPECT_TRUE(hit);
  EXPECT_TRUE(plant.state().any_at_limit);
  EXPECT_LT(plant.state().tau_limit.minCoeff(), 0.0);  // stops push back against +0.5 N m
}

TEST(PlantLimits, TorqueSaturationIsReported) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  BulletPlant plant(model);
  plant.SetTorqueLimitsEnabled(true);
  plant.SetTorqueLimits(Eigen::VectorXd::Constant(n, 1.0));
  Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
  tau[1] = 3.0;
  tau[2] = -0.5;
  ASSERT_TRUE(plant.Step(tau));
  EXPECT_EQ(plant.state().tau[1], 1.0);
  EXPECT_EQ(plant.state().tau[2], -0.5);
  EXPECT_EQ(plant.state().saturated[1], 1);
  EXPECT_EQ(plant.state().saturated[2], 0);
  EXPECT_TRUE(plant.state().any_saturated);
  EXPECT_EQ(plant.state().tau_cmd[1], 3.0);
}

TEST(PlantDivergence, FlagsAndFreezesUntilReset) {
  const ArmModel model = AssetModel();
  const int n = model.dof();
  BulletPlant plant(model);
  ASSERT_TRUE(plant.Step(Eigen::VectorXd::Zero(n)));
  const Eigen::VectorXd q_before = plant.state().q;
  Eigen::VectorXd bad = Eigen::VectorXd::Zero(n);
  bad[3] = std::nan("");
  EXPECT_FALSE(plant.Step(bad));
  EXPECT_TRUE(plant.diverged());
  EXPECT_STREQ(plant.state().divergence_reason, "non-finite torque command");
  EXPECT_FALSE(plant.Step(Eigen::VectorXd::Zero(n)));
  EXPECT_EQ((plant.state().q - q_before).norm(), 0.0);
  plant.Reset(Eigen::VectorXd::Zero(n));
  EXPECT_FALSE(plant.diverged());
  // A runaway torque on the light wrist exceeds max_speed within a few steps.
  bool ok = true;
  for (int k = 0; k < 100 && ok; ++k) ok = plant.Step(Eigen::VectorXd::Constant(n, 1e4));
  EXPECT_FALSE(ok);
  EXPECT_STREQ(plant.state().divergence_reason, "joint speed above max_speed");
  EXPECT_TRUE(plant.state().q.allFinite());
  EXPECT_FALSE(plant.Step(Eigen::VectorXd::Zero(n - 1)));
}

TEST(PlantConfig, RejectsBadSettings) {
  const ArmModel model = AssetModel();
  BulletPlant plant(model);
  EXPECT_THROW(plant.SetTimeStep(0.0), std::invalid_argument);
  EXPECT_THROW(plant.SetSubsteps(0), std::invalid_argument);
  EXPECT_THROW(plant.SetFriction(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(2)),
               std::invalid_argument);
  EXPECT_THROW(plant.Reset(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_FALSE(plant.SetJointDisturbance(Eigen::VectorXd::Zero(2)));
  plant.SetTimeStep(2e-3);
  ASSERT_TRUE(plant.Step(Eigen::VectorXd::Zero(model.dof())));
  EXPECT_DOUBLE_EQ(plant.state().t, 2e-3);
}

}  // namespace
}  // namespace armlab
