#include "control/ik.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "control/trajectory.h"
#include "test_util.h"

namespace armlab::control {
namespace {

using testing::Arm;

struct PathRms {
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();
  double mean_iterations = 0;
  int not_converged = 0;
};

// Solves the spiral warm-started, sample every `dt`, scores the true position error per axis.
PathRms SolveSpiral(IkOptions o, double dt, double duration) {
  const ArmModel& m = Arm();
  IkSolver s(m);
  ArmData d(m);
  SpiralParams sp;
  sp.duration = duration;
  SpiralPath path(sp);
  Eigen::VectorXd q = testing::SpiralSeed(m);
  CartesianState x;
  PathRms out;
  const int n = static_cast<int>(duration / dt) + 1;
  for (int k = 0; k < n; ++k) {
    path.Evaluate(k * dt, &x);
    const IkResult& r = s.Solve(x.pose, q, o);
    q = r.q;
    out.rms += (x.pose.translation() - TipPose(m, d, q).translation()).cwiseAbs2();
    out.mean_iterations += r.iterations;
    out.not_converged += !r.converged();
  }
  out.rms = (out.rms / n).cwiseSqrt();
  out.mean_iterations /= n;
  return out;
}

TEST(Ik, IgdikAlongTheSpiralMeetsTable1) {
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  o.solver = IkSolverType::kIgdik;
  o.max_iterations = 5000;
  const PathRms r = SolveSpiral(o, 0.04, 8.0);
  // Table 1: 5.18e-10 / 2.54e-10 / 3.38e-10 m; the bar is 5e-10 m per axis.
  EXPECT_LE(r.rms.maxCoeff(), 5e-10) << r.rms.transpose();
  EXPECT_EQ(r.not_converged, 0);
  std::printf("IGDIK rms %.3e %.3e %.3e m, %.1f iterations per sample\n", r.rms.x(), r.rms.y(),
              r.rms.z(), r.mean_iterations);
}

TEST(Ik, IgdikExponentialAverageOption) {
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  o.solver = IkSolverType::kIgdik;
  o.igdik_ema = true;
  o.max_iterations = 5000;
  const PathRms r = SolveSpiral(o, 0.05, 2.0);
  EXPECT_LE(r.rms.maxCoeff(), 5e-10) << r.rms.transpose();
}

TEST(Ik, GradientNormalizationStallsAboveIgdik) {
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  o.solver = IkSolverType::kGradNorm;
  o.max_iterations = 2000;
  const PathRms r = SolveSpiral(o, 0.01, 0.2);
  // Fixed normalized step a = 1e-5 rad: it stops improving near the step size.
  EXPECT_LT(r.rms.maxCoeff(), 1e-4);
  EXPECT_GT(r.rms.maxCoeff(), 1e-8);
}

TEST(Ik, DlsAlongTheSpiralInFewIterations) {
  IkOptions o = testing::SpiralIk();
  o.restarts = 0;
  const PathRms r = SolveSpiral(o, 0.01, 8.0);
  EXPECT_LE(r.rms.maxCoeff(), 1e-10) << r.rms.transpose();
  EXPECT_LE(r.mean_iterations, 5);  // measured ~3 at 1 kHz
  EXPECT_EQ(r.not_converged, 0);
}

TEST(Ik, SpiralReachableTo9p5SecondsNotAt10) {
  IkSolver s(Arm());
  IkOptions o = testing::SpiralIk();
  o.restarts = 60;
  SpiralParams sp;
  sp.duration = 10.0;
  SpiralPath path(sp);
  CartesianState x;
  path.Evaluate(9.5, &x);
  EXPECT_TRUE(s.Solve(x.pose, testing::SpiralSeed(Arm()), o).converged());
  path.Evaluate(10.0, &x);
  const IkResult& r = s.Solve(x.pose, testing::SpiralSeed(Arm()), o);
  EXPECT_FALSE(r.converged());
  EXPECT_GT(r.position_error, 1e-4);
}

// Random reachable poses (FK of uniform joint vectors within the limits), solved cold from
// q = 0 with restarts; every one to 1e-9 m and 1e-8 rad, the solution within the limits.
TEST(Ik, RandomReachablePosesColdWithinLimits) {
  const ArmModel& m = Arm();
  IkSolver s(m);
  ArmData d(m);
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> u(0, 1);
  IkOptions o;
  o.tol_position = 1e-9;
  o.tol_rotation = 1e-8;
  o.restarts = 30;
  const Eigen::VectorXd lo = m.LowerLimits(), hi = m.UpperLimits();
  int solved = 0;
  const int N = 200;
  for (int k = 0; k < N; ++k) {
    Eigen::VectorXd q(m.dof());
    for (int i = 0; i < m.dof(); ++i) q[i] = lo[i] + (hi[i] - lo[i]) * u(rng);
    const Eigen::Isometry3d target = TipPose(m, d, q);
    const IkResult& r = s.Solve(target, Eigen::VectorXd::Zero(m.dof()), o);
    // Scored by the true pose error, not the solver's word.
    const Vector6d err = PoseError(target, TipPose(m, d, r.q));
    const bool ok = err.head<3>().norm() <= 1e-9 && err.tail<3>().norm() <= 1e-8;
    solved += ok;
    EXPECT_EQ(ok, r.converged());
    EXPECT_TRUE((r.q.array() >= lo.array()).all() && (r.q.array() <= hi.array()).all());
  }
  EXPECT_EQ(solved, N);
}

TEST(Ik, LimitsAreRespectedWhenTheTargetNeedsToLeaveThem) {
  const ArmModel& m = Arm();
  IkSolver s(m);
  ArmData d(m);
  Eigen::VectorXd q = (m.LowerLimits() + m.UpperLimits()) / 2;
  q[0] = m.UpperLimits()[0] + 0.3;  // target only reachable beyond joint 1's upper limit
  const Eigen::Isometry3d target = TipPose(m, d, q);
  IkOptions o;
  const IkResult& r = s.Solve(target, (m.LowerLimits() + m.UpperLimits()) / 2, o);
  EXPECT_FALSE(r.converged());
  EXPECT_LE(r.q[0], m.UpperLimits()[0]);
  IkOptions free = o;
  free.respect_limits = false;
  EXPECT_TRUE(s.Solve(target, (m.LowerLimits() + m.UpperLimits()) / 2, free).converged());
}

// The real 7-joint arm: the null-space task keeps the pose exact and moves the posture towards
// the middle of the joint ranges; along a path the reference velocity includes that motion.
TEST(Ik, NullSpaceTaskOnTheRedundantArm) {
  const ArmModel m = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_right_arm.urdf");
  ASSERT_EQ(m.dof(), 7);
  IkSolver s(m);
  ArmData d(m);
  const Eigen::VectorXd mid = (m.LowerLimits() + m.UpperLimits()) / 2;
  const Eigen::VectorXd half = (m.UpperLimits() - m.LowerLimits()) / 2;
  Eigen::VectorXd q(7);
  // A solution with the upper-arm yaw near its upper limit (1.3 of 1.57 rad, the middle is
  // 0.39): plain DLS seeded there stays there; the null-space task slides along the self-motion
  // manifold towards the middle of the ranges.
  q << -0.5, -0.35, 1.3, -1.3, 0.0, 0.0, 0.4;
  const Eigen::Isometry3d target = TipPose(m, d, q);
  const Eigen::VectorXd seed = q;
  IkOptions plain;
  const IkResult a = s.Solve(target, seed, plain);
  IkOptions ns = plain;
  ns.null_space = NullSpaceTask::kLimits;
  ns.null_space_weight = 0.3;
  const IkResult b = s.Solve(target, seed, ns);
  ASSERT_TRUE(a.converged());
  ASSERT_TRUE(b.converged());
  const double da = ((a.q - mid).cwiseQuotient(half)).norm();
  const double db = ((b.q - mid).cwiseQuotient(half)).norm();
  std::printf("normalised distance from the middle of the ranges: plain %.4f, null space %.4f\n",
              da, db);
  EXPECT_LT(db, da - 0.03);  // measured 0.979 -> 0.915 (one-dimensional self-motion)
  EXPECT_LT((TipPose(m, d, b.q).translation() - target.translation()).norm(), 1e-9);
  EXPECT_THROW(ParseNullSpaceTask("sideways"), std::invalid_argument);
  EXPECT_EQ(ParseNullSpaceTask("rest"), NullSpaceTask::kRest);
}

TEST(Ik, UnreachableTargetReportsFailureAndResiduals) {
  IkSolver s(Arm());
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 2.0, 0, 0;
  for (auto solver : {IkSolverType::kDls, IkSolverType::kIgdik, IkSolverType::kGradNorm}) {
    IkOptions o;
    o.solver = solver;
    o.max_iterations = 300;
    const IkResult& r = s.Solve(far, Eigen::VectorXd::Zero(Arm().dof()), o);
    EXPECT_FALSE(r.converged()) << ToString(solver);
    EXPECT_GT(r.position_error, 1.0) << ToString(solver);
    EXPECT_GT(r.iterations, 0);
  }
}

// After a solve the solver's last kinematics pass is at the result (what IkReference takes J
// and Jdot qd from), and it says so only for exactly that q.
TEST(Ik, KinematicsAtTheResult) {
  const ArmModel& m = Arm();
  IkSolver s(m);
  ArmData d(m);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int t = 0; t < 20; ++t) {
    Eigen::VectorXd q(m.dof());
    for (int i = 0; i < m.dof(); ++i) q[i] = u(rng);
    const Eigen::Isometry3d target = TipPose(m, d, q);
    Eigen::VectorXd seed = q;
    seed[0] += 0.05;
    IkOptions o;
    o.respect_limits = false;  // the random q may leave the asset's limits
    const IkResult& r = s.Solve(target, seed, o);
    ASSERT_TRUE(r.converged());
    const ArmData* kin = s.KinematicsAt(r.q);
    ASSERT_NE(kin, nullptr);
    EXPECT_EQ(kin->oMtip.matrix(), TipPose(m, d, r.q).matrix());
    EXPECT_EQ(kin->S, d.S);
    Eigen::VectorXd other = r.q;
    other[1] = std::nextafter(other[1], 10.0);
    EXPECT_EQ(s.KinematicsAt(other), nullptr);
  }
}

TEST(Ik, ParseSolverNames) {
  EXPECT_EQ(ParseIkSolver("igdik"), IkSolverType::kIgdik);
  EXPECT_EQ(ParseIkSolver("gradnorm"), IkSolverType::kGradNorm);
  EXPECT_EQ(ParseIkSolver("dls"), IkSolverType::kDls);
  EXPECT_THROW(ParseIkSolver("newton"), std::invalid_argument);
}

}  // namespace
}  // namespace armlab::control
