#include "control/trajectory.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>

#include "test_util.h"

namespace armlab::control {
namespace {

using testing::Arm;

TEST(Trajectory, EulerZyxIsYawPitchRollAboutMovingAxes) {
  const double r = 0.3, p = -0.7, y = 1.1;
  const Eigen::Matrix3d R = EulerZYX(r, p, y);
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p),
               cy = std::cos(y), sy = std::sin(y);
  Eigen::Matrix3d E;  // the textbook closed form of Rz(y) Ry(p) Rx(r)
  E << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  EXPECT_LT((R - E).norm(), 1e-14);
}

TEST(Trajectory, MinimumJerkBoundaries) {
  const MinJerk a = MinimumJerk(0), b = MinimumJerk(1), m = MinimumJerk(0.5);
  EXPECT_DOUBLE_EQ(a.s, 0);
  EXPECT_DOUBLE_EQ(b.s, 1);
  EXPECT_DOUBLE_EQ(a.ds, 0);
  EXPECT_DOUBLE_EQ(b.ds, 0);
  EXPECT_DOUBLE_EQ(a.dds, 0);
  EXPECT_DOUBLE_EQ(b.dds, 0);
  EXPECT_DOUBLE_EQ(m.s, 0.5);
  EXPECT_DOUBLE_EQ(m.ds, 1.875);
}

// Velocity and acceleration of a path against central differences of its pose.
void CheckDerivatives(const CartesianPath& path, double t) {
  const double h = 1e-5;
  CartesianState a, b, c;
  path.Evaluate(t - h, &a);
  path.Evaluate(t, &b);
  path.Evaluate(t + h, &c);
  const Eigen::Vector3d v = (c.pose.translation() - a.pose.translation()) / (2 * h);
  const Eigen::Vector3d w = LogSO3(c.pose.linear() * a.pose.linear().transpose()) / (2 * h);
  EXPECT_LT((v - b.velocity.head<3>()).norm(), 1e-8) << "t = " << t;
  EXPECT_LT((w - b.velocity.tail<3>()).norm(), 1e-8) << "t = " << t;
  const Vector6d acc = (c.velocity - a.velocity) / (2 * h);
  EXPECT_LT((acc - b.acceleration).norm(), 1e-6) << "t = " << t;
}

TEST(Trajectory, SpiralIsThePapersCurve) {
  SpiralPath s;
  CartesianState x;
  s.Evaluate(0.5, &x);
  EXPECT_NEAR(x.pose.translation().x(), 0.02 * std::cos(M_PI * 0.5) + 0.1, 1e-15);
  EXPECT_NEAR(x.pose.translation().y(), 0.02 * std::sin(M_PI * 0.5) + 0.1, 1e-15);
  EXPECT_NEAR(x.pose.translation().z(), 0.05 * 0.5 + 0.1, 1e-15);
  EXPECT_LT((x.pose.linear() - EulerZYX(M_PI / 4, M_PI / 3, M_PI / 6)).norm(), 1e-15);
  for (double t : {0.3, 1.7, 4.2}) CheckDerivatives(s, t);
}

TEST(Trajectory, CartesianWaypointsRestAtEachWaypoint) {
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity(), b = a, c = a;
  b.translation() << 0.1, -0.05, 0.2;
  b.linear() = EulerZYX(0.2, 0.4, -0.3);
  c.translation() << 0.0, 0.1, 0.1;
  c.linear() = EulerZYX(-0.5, 0.1, 0.9);
  CartesianWaypointPath p({a, b, c}, {1.0, 2.0});
  EXPECT_DOUBLE_EQ(p.Duration(), 3.0);
  CartesianState x;
  p.Evaluate(1.0, &x);
  EXPECT_LT((x.pose.translation() - b.translation()).norm(), 1e-15);
  EXPECT_LT((x.pose.linear() - b.linear()).norm(), 1e-12);
  EXPECT_LT(x.velocity.norm(), 1e-15);
  p.Evaluate(3.0, &x);
  EXPECT_LT((x.pose.linear() - c.linear()).norm(), 1e-12);
  for (double t : {0.4, 1.6, 2.5}) CheckDerivatives(p, t);
  EXPECT_THROW(CartesianWaypointPath({a}, {}), std::invalid_argument);
  EXPECT_THROW(CartesianWaypointPath({a, b}, {0.0}), std::invalid_argument);
}

TEST(Trajectory, JointWaypoints) {
  Eigen::VectorXd a(2), b(2);
  a << 0, 1;
  b << 1, -1;
  JointWaypointPath p({a, b}, {2.0});
  JointReference r{Eigen::VectorXd(2), Eigen::VectorXd(2), Eigen::VectorXd(2)};
  p.Evaluate(1.0, &r);
  EXPECT_NEAR(r.q[0], 0.5, 1e-15);
  EXPECT_NEAR(r.qd[0], 1.875 / 2.0, 1e-15);
  JointReference r1 = r, r2 = r;
  p.Evaluate(0.7 - 1e-6, &r1);
  p.Evaluate(0.7 + 1e-6, &r2);
  p.Evaluate(0.7, &r);
  EXPECT_LT(((r2.q - r1.q) / 2e-6 - r.qd).norm(), 1e-8);
  EXPECT_LT(((r2.qd - r1.qd) / 2e-6 - r.qdd).norm(), 1e-6);
}

// q_d, qd_d, qdd_d of the IK'd spiral: J qd_d reproduces the twist and both derivatives agree
// with central differences of the IK solution.
TEST(Trajectory, IkReferenceDerivativesAreConsistent) {
  const ArmModel& m = Arm();
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  IkReference gen(m, o);
  SpiralPath s;
  ArmData d(m);
  const double t = 1.3, h = 1e-4;
  CartesianState x;
  JointReference ref[3];
  gen.Reset(testing::SpiralSeed(m));
  for (int k = 0; k <= static_cast<int>(t / 0.01); ++k) {  // walk the branch up to t - h
    s.Evaluate(std::min(k * 0.01, t - h), &x);
    gen.Update(x);
  }
  for (int i = 0; i < 3; ++i) {
    s.Evaluate(t + (i - 1) * h, &x);
    ref[i] = gen.Update(x);
    EXPECT_TRUE(gen.ik_result().converged());
  }
  s.Evaluate(t, &x);
  const Vector6d twist = FrameJacobian(m, d, ref[1].q) * ref[1].qd;
  EXPECT_LT((twist - x.velocity).norm(), 1e-9);
  EXPECT_LT(((ref[2].q - ref[0].q) / (2 * h) - ref[1].qd).norm(), 1e-6);
  EXPECT_LT(((ref[2].qd - ref[0].qd) / (2 * h) - ref[1].qdd).norm(), 1e-4);
}

// The sampled reference reproduces the path's twist and acceleration through the model:
// J qd_d = V and J qdd_d + Jdot qd_d = A at every sample (qd_d, qdd_d from the solver's last
// kinematics pass, checked here on fresh ones).
TEST(Trajectory, SampledReferenceReproducesTheTaskAcceleration) {
  const ArmModel& m = Arm();
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  SpiralParams sp;
  sp.duration = 1.0;
  const SpiralPath path(sp);
  const JointTrajectory tr = SampleIk(m, path, 1e-3, testing::SpiralSeed(m), o);
  ArmData d(m);
  CartesianState x;
  double worst_v = 0.0, worst_a = 0.0;
  for (size_t k = 0; k < tr.t.size(); ++k) {
    ASSERT_TRUE(tr.ik[k].converged());
    path.Evaluate(tr.t[k], &x);
    const Vector6d jdqd = FrameJdotQd(m, d, tr.q[k], tr.qd[k]);
    worst_v = std::max(worst_v, (d.J * tr.qd[k] - x.velocity).norm() / x.velocity.norm());
    worst_a =
        std::max(worst_a, (d.J * tr.qdd[k] + jdqd - x.acceleration).norm() / x.acceleration.norm());
  }
  std::printf("J qd_d - V: %.2e, J qdd_d + Jdot qd_d - A: %.2e (relative, max)\n", worst_v,
              worst_a);
  EXPECT_LT(worst_v, 1e-9);
  EXPECT_LT(worst_a, 1e-9);
}

TEST(Trajectory, SampledTrajectoryInterpolates) {
  const ArmModel& m = Arm();
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  SpiralParams sp;
  sp.duration = 0.5;
  const JointTrajectory tr = SampleIk(m, SpiralPath(sp), 0.01, testing::SpiralSeed(m), o);
  ASSERT_EQ(tr.t.size(), 51u);
  for (const auto& r : tr.ik) EXPECT_TRUE(r.converged());
  JointReference r{Eigen::VectorXd(m.dof()), Eigen::VectorXd(m.dof()), Eigen::VectorXd(m.dof())};
  tr.At(0.105, &r);
  EXPECT_LT((r.q - 0.5 * (tr.q[10] + tr.q[11])).norm(), 1e-12);
  tr.At(9.0, &r);
  EXPECT_EQ(r.q, tr.q.back());
}

}  // namespace
}  // namespace armlab::control
