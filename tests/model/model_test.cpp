// Self-consistency of the analytic model, and the asset against the paper's D-H table.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "engine/model/dynamics.h"
#include "test_urdfs.h"

namespace armlab {
namespace {

ArmModel Asset() { return LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf"); }

Eigen::VectorXd Random(std::mt19937& rng, int n, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

// Table 2, modified D-H: T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i) TransZ(d_i).
Eigen::Isometry3d DhProduct(const Eigen::VectorXd& q) {
  const double kAlpha[6] = {0, -90, -90, -90, 90, -90};
  const double kA[6] = {0, 0.028046, 0.01, -0.035, 0.035, 0};
  const double kD[6] = {0.05978, 0, 0.2895, 0, 0.2655, 0};
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 6; ++i) {
    T = T * Eigen::AngleAxisd(kAlpha[i] * M_PI / 180.0, Eigen::Vector3d::UnitX()) *
        Eigen::Translation3d(kA[i], 0, 0) * Eigen::AngleAxisd(q[i], Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(0, 0, kD[i]);
  }
  return T;
}

TEST(Asset, ForwardKinematicsEqualsDhProduct) {
  const ArmModel model = Asset();
  ASSERT_EQ(model.dof(), 6);
  EXPECT_EQ(model.base_link, "link0");
  EXPECT_EQ(model.tip_link, "tool");
  ArmData data(model);
  std::mt19937 rng(1);
  double worst = 0.0;
  for (int t = 0; t < 1000; ++t) {
    const Eigen::VectorXd q = Random(rng, 6, M_PI);
    const Eigen::Isometry3d T = TipPose(model, data, q);
    const Eigen::Isometry3d D = DhProduct(q);
    worst = std::max(worst, (T.matrix() - D.matrix()).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Asset, InertialsFollowTable3) {
  const ArmModel model = Asset();
  const double kMass[6] = {0.242, 0.744, 0.574, 0.711, 0.132, 0.005};
  const double kInertia[6] = {0.000263, 0.000623, 0.000214, 0.000178, 0.0007, 0.0001};
  for (int i = 0; i < 6; ++i) {
    EXPECT_DOUBLE_EQ(model.bodies[static_cast<size_t>(i)].mass, kMass[i]);
    EXPECT_TRUE(model.bodies[static_cast<size_t>(i)].inertia.isApprox(kInertia[i] *
                                                                      Eigen::Matrix3d::Identity()));
  }
}

class Consistency : public ::testing::TestWithParam<int> {
 protected:
  ArmModel Model() const {
    ArmModel m = GetParam() == 0 ? Asset() : LoadUrdfString(testing::RandomChainUrdf(3), "r3");
    m.gravity = Eigen::Vector3d(-9.69, 0.1, 1.51);
    return m;
  }
};

TEST_P(Consistency, JacobianMatchesFiniteDifferences) {
  const ArmModel model = Model();
  ArmData data(model);
  const int n = model.dof();
  std::mt19937 rng(2);
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd q = Random(rng, n, 2.0);
    const Matrix6Xd J = FrameJacobian(model, data, q);
    const Eigen::Isometry3d T0 = TipPose(model, data, q);
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      const Eigen::Isometry3d Tp = TipPose(model, data, qp);
      const Eigen::Isometry3d Tm = TipPose(model, data, qm);
      const Eigen::Vector3d dp = (Tp.translation() - Tm.translation()) / (2 * h);
      const Eigen::Vector3d dw = (LogSO3(Tp.linear() * T0.linear().transpose()) -
                                  LogSO3(Tm.linear() * T0.linear().transpose())) /
                                 (2 * h);
      EXPECT_LT((J.col(i).head<3>() - dp).norm(), 1e-8);
      EXPECT_LT((J.col(i).tail<3>() - dw).norm(), 1e-8);
    }
  }
}

TEST_P(Consistency, EquationOfMotionMatchesRnea) {
  const ArmModel model = Model();
  ArmData data(model);
  const int n = model.dof();
  std::mt19937 rng(3);
  for (int t = 0; t < 50; ++t) {
    const Eigen::VectorXd q = Random(rng, n, 2.0), qd = Random(rng, n, 3.0),
                          qdd = Random(rng, n, 5.0);
    const Eigen::VectorXd lhs = MassMatrix(model, data, q) * qdd +
                                CoriolisMatrix(model, data, q, qd) * qd +
                                GravityTorques(model, data, q);
    EXPECT_LT((lhs - InverseDynamics(model, data, q, qd, qdd)).cwiseAbs().maxCoeff(), 1e-11);
  }
}

// One kinematics pass for everything (the controller's tick) gives what the separate
// functions give; G from the composite mass moments equals the RNEA's.
TEST_P(Consistency, ComputeAllTermsEqualsTheSeparateFunctions) {
  const ArmModel model = Model();
  ArmData all(model), one(model);
  const int n = model.dof();
  std::mt19937 rng(4);
  for (int t = 0; t < 30; ++t) {
    const Eigen::VectorXd q = Random(rng, n, 2.0), qd = Random(rng, n, 3.0);
    ComputeAllTerms(model, all, q, qd);
    const double sM = std::max(1.0, all.M.cwiseAbs().maxCoeff());
    EXPECT_LE((all.M - MassMatrix(model, one, q)).cwiseAbs().maxCoeff(), 1e-14 * sM);
    const Eigen::MatrixXd C = CoriolisMatrix(model, one, q, qd);
    EXPECT_LE((all.C - C).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, C.cwiseAbs().maxCoeff()));
    const Eigen::VectorXd G = GravityTorques(model, one, q);
    EXPECT_LE((all.G - G).cwiseAbs().maxCoeff(), 1e-13 * std::max(1.0, G.cwiseAbs().maxCoeff()));
    EXPECT_LE((all.J - FrameJacobian(model, one, q)).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LE((all.oMtip.matrix() - TipPose(model, one, q).matrix()).cwiseAbs().maxCoeff(), 1e-15);
    // M a + C w + G in one pass, on the kinematics of either entry point.
    const Eigen::VectorXd w = Random(rng, n, 3.0), a = Random(rng, n, 5.0);
    const Eigen::VectorXd want = all.M * a + all.C * w + all.G;
    const double s = std::max(1.0, want.cwiseAbs().maxCoeff());
    EXPECT_LE((MCGProduct(model, all, qd, w, a) - want).cwiseAbs().maxCoeff(), 1e-13 * s);
    // The compact CRBA of ComputeKinematicTerms / MassMatrixFromKinematics against the 6 x 6 one.
    ComputeKinematicTerms(model, one, q, true);
    EXPECT_LE((one.M - all.M).cwiseAbs().maxCoeff(), 1e-14 * sM);
    EXPECT_LE((MassMatrixFromKinematics(model, one) - all.M).cwiseAbs().maxCoeff(), 1e-14 * sM);
    ComputeKinematicTerms(model, one, q, false);
    EXPECT_LE((MCGProduct(model, one, qd, w, a) - want).cwiseAbs().maxCoeff(), 1e-13 * s);
    // The bias C qd + G on the same kinematics.
    const Eigen::VectorXd bias = all.C * qd + all.G;
    const double sb = std::max(1.0, bias.cwiseAbs().maxCoeff());
    EXPECT_LE((BiasFromKinematics(model, one, qd) - bias).cwiseAbs().maxCoeff(), 1e-13 * sb);
    EXPECT_LE((BiasFromKinematics(model, all, qd) - bias).cwiseAbs().maxCoeff(), 1e-13 * sb);
    EXPECT_LE((one.G - all.G).cwiseAbs().maxCoeff(), 1e-14 * std::max(1.0, all.G.norm()));
    const Eigen::VectorXd cqd = all.C * qd;
    EXPECT_LE((CoriolisTorques(model, one, q, qd) - cqd).cwiseAbs().maxCoeff(),
              1e-13 * std::max(1.0, cqd.cwiseAbs().maxCoeff()));
  }
}

TEST_P(Consistency, MdotMinus2CIsSkewSymmetric) {
  const ArmModel model = Model();
  ArmData data(model);
  const int n = model.dof();
  std::mt19937 rng(4);
  for (int t = 0; t < 20; ++t) {
    const Eigen::VectorXd q = Random(rng, n, 2.0), qd = Random(rng, n, 3.0);
    const double h = 1e-6;
    const Eigen::MatrixXd Mp = MassMatrix(model, data, q + h * qd);
    const Eigen::MatrixXd Mm = MassMatrix(model, data, q - h * qd);
    const Eigen::MatrixXd Mdot = (Mp - Mm) / (2 * h);
    const Eigen::MatrixXd N = Mdot - 2.0 * CoriolisMatrix(model, data, q, qd);
    EXPECT_LT((N + N.transpose()).cwiseAbs().maxCoeff(), 1e-7);
  }
}

TEST_P(Consistency, MassMatrixSymmetricPositiveDefinite) {
  const ArmModel model = Model();
  ArmData data(model);
  std::mt19937 rng(5);
  for (int t = 0; t < 20; ++t) {
    const Eigen::MatrixXd M = MassMatrix(model, data, Random(rng, model.dof(), 3.0));
    EXPECT_LT((M - M.transpose()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(M).eigenvalues().minCoeff(), 0.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Models, Consistency, ::testing::Values(0, 1));

// The analytic Jdot(q, qd) qd against a central difference of FrameJacobian along qd, for every
// frame of the paper's asset, a random chain (prismatic and continuous joints, a fixed link
// inside) and the real 7-joint arm; J from the same pass equals FrameJacobian's.
TEST(Model, JdotQdMatchesCentralDifferenceOfTheJacobian) {
  std::vector<ArmModel> models = {
      Asset(), LoadUrdfString(testing::RandomChainUrdf(3), "r3"),
      LoadUrdfString(testing::RandomChainUrdf(9, 5), "r9"),
      LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf",
               LoadOptions{"body_link", "r_eef_grasp_link"})};
  std::mt19937 rng(11);
  double worst = 0.0;
  for (const ArmModel& model : models) {
    SCOPED_TRACE(model.source);
    ArmData data(model), fd(model);
    const int n = model.dof();
    for (int t = 0; t < 20; ++t) {
      const Eigen::VectorXd q = Random(rng, n, 2.0), qd = Random(rng, n, 3.0);
      for (int frame = -1; frame < static_cast<int>(model.frames.size()); ++frame) {
        const Vector6d a = FrameJdotQd(model, data, q, qd, frame);
        EXPECT_EQ(data.J, FrameJacobian(model, fd, q, frame));
        const double h = 1e-6;
        const Matrix6Xd Jp = FrameJacobian(model, fd, q + h * qd, frame);
        const Matrix6Xd Jm = FrameJacobian(model, fd, q - h * qd, frame);
        const Vector6d want = (Jp - Jm) * qd / (2 * h);
        const double scale = std::max(want.norm(), 1e-3 * qd.squaredNorm());
        const double err = (a - want).norm() / scale;
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-7) << "frame " << frame;
      }
    }
  }
  std::printf("Jdot qd against the central difference: max relative error %.2e\n", worst);
}

// The one-frame FK gives ForwardKinematics' numbers, bit for bit, for the bodies and that frame.
TEST(Model, FrameForwardKinematicsEqualsForwardKinematicsOnItsFrame) {
  const ArmModel model = LoadUrdfString(testing::RandomChainUrdf(3), "r3");
  ArmData full(model), one(model);
  std::mt19937 rng(12);
  for (int t = 0; t < 10; ++t) {
    const Eigen::VectorXd q = Random(rng, model.dof(), 2.0);
    ForwardKinematics(model, full, q);
    for (int frame = -1; frame < static_cast<int>(model.frames.size()); ++frame) {
      FrameForwardKinematics(model, one, q, frame);
      const size_t fi = static_cast<size_t>(frame < 0 ? model.tip_frame : frame);
      EXPECT_EQ(one.oMf[fi].matrix(), full.oMf[fi].matrix());
      EXPECT_EQ(one.S, full.S);
      for (size_t b = 0; b < one.oMb.size(); ++b) {
        EXPECT_EQ(one.oMb[b].matrix(), full.oMb[b].matrix());
      }
    }
    EXPECT_EQ(one.oMtip.matrix(), full.oMtip.matrix());
  }
}

TEST(Model, ScaledInertiaScalesMCGExactly) {
  ArmModel model = Asset();
  model.gravity = Eigen::Vector3d(-9.69, 0.0, 1.51);
  const ArmModel nominal = ScaleInertia(model, 1.5);
  ArmData a(model), b(nominal);
  std::mt19937 rng(6);
  const Eigen::VectorXd q = Random(rng, 6, 2.0), qd = Random(rng, 6, 2.0);
  EXPECT_TRUE(MassMatrix(nominal, b, q).isApprox(1.5 * MassMatrix(model, a, q), 1e-14));
  EXPECT_TRUE(
      CoriolisMatrix(nominal, b, q, qd).isApprox(1.5 * CoriolisMatrix(model, a, q, qd), 1e-14));
  EXPECT_TRUE(GravityTorques(nominal, b, q).isApprox(1.5 * GravityTorques(model, a, q), 1e-14));
  EXPECT_THROW(ScaleInertia(model, 0.0), ModelError);
}

TEST(Model, NaiveGravityLeavesJointOneUnloaded) {
  // paper-notes: with gravity along -z0, joint 1 never carries gravity; the derived one does.
  ArmModel model = Asset();
  ArmData data(model);
  std::mt19937 rng(8);
  double naive = 0.0, derived = 0.0;
  for (int t = 0; t < 100; ++t) {
    const Eigen::VectorXd q = Random(rng, 6, 2.0);
    model.gravity = Eigen::Vector3d(0, 0, -9.81);
    naive = std::max(naive, std::abs(GravityTorques(model, data, q)[0]));
    model.gravity = Eigen::Vector3d(-9.6926, -0.0062, 1.5134);
    derived = std::max(derived, std::abs(GravityTorques(model, data, q)[0]));
  }
  EXPECT_LT(naive, 1e-14);
  EXPECT_GT(derived, 0.5);
}

TEST(Model, PoseErrorAndLogMap) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized()).matrix();
  EXPECT_TRUE(LogSO3(R).isApprox(0.3 * Eigen::Vector3d(1, 2, 3).normalized(), 1e-14));
  const Eigen::Matrix3d Rpi = Eigen::AngleAxisd(M_PI - 1e-9, Eigen::Vector3d::UnitY()).matrix();
  EXPECT_NEAR(LogSO3(Rpi).norm(), M_PI - 1e-9, 1e-9);
  const Eigen::Matrix3d Rs = Eigen::AngleAxisd(1e-13, Eigen::Vector3d::UnitZ()).matrix();
  EXPECT_NEAR(LogSO3(Rs).z(), 1e-13, 1e-20);
}

}  // namespace
}  // namespace armlab
