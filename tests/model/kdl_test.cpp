// The analytic model against KDL (Debian's liborocos-kdl), on the same URDF text.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacdotsolver.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <random>
#include <sstream>

#include "engine/model/dynamics.h"
#include "kdl_from_urdf.h"
#include "test_urdfs.h"

namespace armlab {
namespace {

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

KDL::JntArray ToKdl(const Eigen::VectorXd& v) {
  KDL::JntArray a(static_cast<unsigned>(v.size()));
  a.data = v;
  return a;
}

Vector6d ToEigen(const KDL::Twist& t) {
  Vector6d v;
  v << t.vel.x(), t.vel.y(), t.vel.z(), t.rot.x(), t.rot.y(), t.rot.z();
  return v;
}

struct Case {
  std::string name;
  std::string xml;
  std::string base, tip;
  Eigen::Vector3d gravity;
};

class KdlCrossCheck : public ::testing::TestWithParam<int> {};

std::vector<Case> Cases() {
  return {
      {"asset", ReadAll(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf"), "link0", "tool",
       Eigen::Vector3d(-9.6926, -0.0062, 1.5134)},
      {"random1", testing::RandomChainUrdf(1), "base", "tool", Eigen::Vector3d(0.3, -1.2, -9.7)},
      {"random2", testing::RandomChainUrdf(2, 5), "base", "tool", Eigen::Vector3d(0, 0, -9.81)},
  };
}

TEST_P(KdlCrossCheck, KinematicsAndDynamicsAgreeTo1e10) {
  const Case c = Cases()[static_cast<size_t>(GetParam())];
  SCOPED_TRACE(c.name);
  ArmModel model = LoadUrdfString(c.xml, c.name, LoadOptions{c.base, c.tip});
  model.gravity = c.gravity;
  ArmData data(model);
  const KDL::Chain chain = testing::KdlChainFromUrdf(c.xml, c.base, c.tip);
  ASSERT_EQ(static_cast<int>(chain.getNrOfJoints()), model.dof());
  const KDL::Vector g(c.gravity.x(), c.gravity.y(), c.gravity.z());
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  KDL::ChainDynParam dyn(chain, g);
  KDL::ChainIdSolver_RNE rne(chain, g);
  KDL::ChainJntToJacDotSolver jacdot(chain);  // HYBRID: base axes, the tip as reference point
  const int n = model.dof();
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(n), qd(n), qdd(n);
    for (int i = 0; i < n; ++i) {
      q[i] = u(rng);
      qd[i] = u(rng);
      qdd[i] = u(rng);
    }
    const KDL::JntArray kq = ToKdl(q), kqd = ToKdl(qd), kqdd = ToKdl(qdd);

    KDL::Frame f;
    ASSERT_GE(fk.JntToCart(kq, f), 0);
    const Eigen::Isometry3d& T = TipPose(model, data, q);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(T.translation()[r], f.p[r], 1e-12);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(T.linear()(r, k), f.M(r, k), 1e-12);
    }

    KDL::Jacobian kJ(static_cast<unsigned>(n));
    ASSERT_GE(jac.JntToJac(kq, kJ), 0);
    const Matrix6Xd& J = FrameJacobian(model, data, q);
    EXPECT_LT((J - kJ.data).cwiseAbs().maxCoeff(), 1e-10);

    KDL::Twist kjdqd;
    ASSERT_GE(jacdot.JntToJacDot(KDL::JntArrayVel(kq, kqd), kjdqd), 0);
    EXPECT_LT((FrameJdotQd(model, data, q, qd) - ToEigen(kjdqd)).cwiseAbs().maxCoeff(), 1e-10);

    KDL::JntSpaceInertiaMatrix kM(static_cast<unsigned>(n));
    ASSERT_GE(dyn.JntToMass(kq, kM), 0);
    EXPECT_LT((MassMatrix(model, data, q) - kM.data).cwiseAbs().maxCoeff(), 1e-10);

    KDL::JntArray kc(static_cast<unsigned>(n)), kg(static_cast<unsigned>(n));
    ASSERT_GE(dyn.JntToCoriolis(kq, kqd, kc), 0);
    EXPECT_LT((CoriolisMatrix(model, data, q, qd) * qd - kc.data).cwiseAbs().maxCoeff(), 1e-10);
    ASSERT_GE(dyn.JntToGravity(kq, kg), 0);
    EXPECT_LT((GravityTorques(model, data, q) - kg.data).cwiseAbs().maxCoeff(), 1e-10);

    KDL::JntArray ktau(static_cast<unsigned>(n));
    KDL::Wrenches fext(chain.getNrOfSegments(), KDL::Wrench::Zero());
    ASSERT_GE(rne.CartToJnt(kq, kqd, kqdd, fext, ktau), 0);
    EXPECT_LT((InverseDynamics(model, data, q, qd, qdd) - ktau.data).cwiseAbs().maxCoeff(), 1e-10);
  }
}

INSTANTIATE_TEST_SUITE_P(Chains, KdlCrossCheck, ::testing::Values(0, 1, 2));

// The real robot's chain: kinematics against KDL (its off-chain links carry mass, which our
// loader lumps and KDL's chain drops, so dynamics are not compared here).
TEST(KdlCrossCheck, RealRobotKinematics) {
  const std::string path = std::string(ARMLAB_SHARED_DIR) + "/seed_r7/noid.urdf";
  if (!std::ifstream(path)) GTEST_SKIP() << path << " absent";
  const std::string xml = ReadAll(path);
  const ArmModel model = LoadUrdfString(xml, path, LoadOptions{"body_link", "r_eef_grasp_link"});
  ASSERT_EQ(model.dof(), 7);
  ArmData data(model);
  const KDL::Chain chain = testing::KdlChainFromUrdf(xml, "body_link", "r_eef_grasp_link");
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::ChainJntToJacSolver jac(chain);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) q[i] = u(rng);
    KDL::Frame f;
    ASSERT_GE(fk.JntToCart(ToKdl(q), f), 0);
    const Eigen::Isometry3d& T = TipPose(model, data, q);
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(T.translation()[r], f.p[r], 1e-12);
    KDL::Jacobian kJ(7);
    ASSERT_GE(jac.JntToJac(ToKdl(q), kJ), 0);
    EXPECT_LT((FrameJacobian(model, data, q) - kJ.data).cwiseAbs().maxCoeff(), 1e-10);
  }
}

// The shipped 7-joint arm: J and Jdot qd of the tip against KDL.
TEST(KdlCrossCheck, RightArmAssetJacobianAndJdotQd) {
  const std::string path = std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf";
  const std::string xml = ReadAll(path);
  const ArmModel model = LoadUrdfString(xml, path, LoadOptions{"body_link", "r_eef_grasp_link"});
  ASSERT_EQ(model.dof(), 7);
  ArmData data(model);
  const KDL::Chain chain = testing::KdlChainFromUrdf(xml, "body_link", "r_eef_grasp_link");
  KDL::ChainJntToJacSolver jac(chain);
  KDL::ChainJntToJacDotSolver jacdot(chain);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    Eigen::VectorXd q(7), qd(7);
    for (int i = 0; i < 7; ++i) {
      q[i] = u(rng);
      qd[i] = 2 * u(rng);
    }
    KDL::Jacobian kJ(7);
    ASSERT_GE(jac.JntToJac(ToKdl(q), kJ), 0);
    KDL::Twist kjdqd;
    ASSERT_GE(jacdot.JntToJacDot(KDL::JntArrayVel(ToKdl(q), ToKdl(qd)), kjdqd), 0);
    const Vector6d a = FrameJdotQd(model, data, q, qd);
    EXPECT_LT((data.J - kJ.data).cwiseAbs().maxCoeff(), 1e-10);
    worst = std::max(worst, (a - ToEigen(kjdqd)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-10);
  std::printf("Jdot qd of the 7-joint arm against KDL: max difference %.2e\n", worst);
}

}  // namespace
}  // namespace armlab
