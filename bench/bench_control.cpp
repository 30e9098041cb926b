// IK benchmarks: ours (DLS, the default) against KDL's ChainIkSolverPos_LMA, like with like:
// KDL::epsilon = 1e-15 (its default 1e-6 stops LMA's rotation short of 1e-8 rad), unit weights
// (L = 1; ours rotation_weight 1), the same stopping tolerance (ours: position and rotation
// <= 1e-9; LMA: |L dx|^2 < 1e-18, i.e. |dx| < 1e-9), the same iteration cap per attempt (500),
// no joint limits for either, the same targets, the same cold start q = 0 and the same seeded
// restart sequence. Both are scored by the true pose error of what they return (position
// <= 1e-9 m and rotation <= 1e-9 rad).
//
//   IK/ours, IK/peer           random reachable poses (FK of uniform joint vectors within the
//                              limits), cold from q = 0, up to 30 restarts on failure
//   IKsingle/ours, /peer       the same poses, one attempt from q = 0
//   IKpath/ours, /peer         warm-started along the paper's spiral at 1 kHz (8 s, 8001
//                              samples, no limits: the spiral lies outside them);
//   IKpath/baseline            the paper's IGDIK on the same path (hundreds of iterations)
// Counters: success (fraction), median_us / p99_us per solve, median true position and
// rotation errors, iterations (mean, ours only).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainiksolverpos_lma.hpp>
#include <random>
#include <string>
#include <vector>

#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "kdl_chain.h"

namespace {

using armlab::ArmData;
using armlab::ArmModel;
namespace ctl = armlab::control;

constexpr double kTolPos = 1e-9, kTolRot = 1e-9;
constexpr double kLmaEps = 1e-18;  // |dx|^2: |dx| < 1e-9
constexpr int kRestarts = 30, kMaxIterations = 500;

// KDL's global tolerance (used by its LMA's convergence tests); set before every KDL solve.
void KdlEpsilon() { KDL::epsilon = 1e-15; }

const ArmModel& Arm() {
  static const ArmModel m =
      armlab::LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  return m;
}

using armlab::bench::FromKdl;
using armlab::bench::KdlChain;
using armlab::bench::ToKdl;

struct Targets {
  std::vector<Eigen::Isometry3d> poses;
  std::vector<Eigen::VectorXd> restarts;  // shared seeded restart sequence
};

const Targets& RandomTargets() {
  static const Targets t = [] {
    const ArmModel& m = Arm();
    ArmData d(m);
    std::mt19937 rng(2024);
    std::uniform_real_distribution<double> u(0, 1);
    const Eigen::VectorXd lo = m.LowerLimits(), hi = m.UpperLimits();
    auto draw = [&] {
      Eigen::VectorXd q(m.dof());
      for (int i = 0; i < m.dof(); ++i) q[i] = lo[i] + (hi[i] - lo[i]) * u(rng);
      return q;
    };
    Targets out;
    for (int k = 0; k < 500; ++k) out.poses.push_back(armlab::TipPose(m, d, draw()));
    for (int k = 0; k < kRestarts; ++k) out.restarts.push_back(draw());
    return out;
  }();
  return t;
}

thread_local double g_last_pos = 0, g_last_rot = 0;
bool Good(const Eigen::Isometry3d& target, const Eigen::Isometry3d& got) {
  const armlab::Vector6d e = armlab::PoseError(target, got);
  g_last_pos = e.head<3>().norm();
  g_last_rot = e.tail<3>().norm();
  return g_last_pos <= kTolPos && g_last_rot <= kTolRot;
}

struct Stats {
  std::vector<double> us, pos, rot;
  long ok = 0, n = 0;
  double iterations = 0;
  void Add(double t, bool good) {
    us.push_back(t);
    pos.push_back(g_last_pos);
    rot.push_back(g_last_rot);
    ok += good;
    ++n;
  }
  void Report(benchmark::State& s) {
    std::sort(us.begin(), us.end());
    std::sort(pos.begin(), pos.end());
    std::sort(rot.begin(), rot.end());
    if (!pos.empty()) {
      s.counters["median_pos_m"] = pos[pos.size() / 2];
      s.counters["median_rot_rad"] = rot[rot.size() / 2];
    }
    s.counters["success"] = n ? static_cast<double>(ok) / n : 0;
    s.counters["median_us"] = us.empty() ? 0 : us[us.size() / 2];
    s.counters["p99_us"] = us.empty() ? 0 : us[std::min(us.size() - 1, us.size() * 99 / 100)];
    if (iterations > 0) s.counters["iterations"] = iterations / n;
  }
};

double Since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
}

// Ours: the library's own restarts are its seeded draws; to use the very same seeds as the
// peer, the restarts are driven here from the shared list.
void RandomOurs(benchmark::State& s, int restarts) {
  const ArmModel& m = Arm();
  const Targets& t = RandomTargets();
  ctl::IkSolver solver(m);
  ArmData d(m);
  ctl::IkOptions o;
  o.tol_position = kTolPos;
  o.tol_rotation = kTolRot;
  o.respect_limits = false;
  o.max_iterations = kMaxIterations;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(m.dof());
  Stats st;
  size_t k = 0;
  for (auto _ : s) {
    const Eigen::Isometry3d& target = t.poses[k++ % t.poses.size()];
    const auto t0 = std::chrono::steady_clock::now();
    const ctl::IkResult* r = &solver.Solve(target, zero, o);
    int iters = r->iterations;
    for (int a = 0; a < restarts && !r->converged(); ++a) {
      r = &solver.Solve(target, t.restarts[a], o);
      iters += r->iterations;
    }
    benchmark::DoNotOptimize(r->q.data());
    st.Add(Since(t0), Good(target, armlab::TipPose(m, d, r->q)));
    st.iterations += iters;
  }
  st.Report(s);
}

void RandomPeer(benchmark::State& s, int restarts) {
  const ArmModel& m = Arm();
  const Targets& t = RandomTargets();
  const KDL::Chain chain = KdlChain(m);
  Eigen::Matrix<double, 6, 1> L;
  L.setOnes();
  KdlEpsilon();
  KDL::ChainIkSolverPos_LMA lma(chain, L, kLmaEps, kMaxIterations, 1e-15);
  KDL::ChainFkSolverPos_recursive fk(chain);
  const int n = m.dof();
  KDL::JntArray seed(n), out(n);
  KDL::Frame F;
  Stats st;
  size_t k = 0;
  for (auto _ : s) {
    const Eigen::Isometry3d& target = t.poses[k++ % t.poses.size()];
    const KDL::Frame goal = ToKdl(target);
    const auto t0 = std::chrono::steady_clock::now();
    seed.data.setZero();
    lma.CartToJnt(seed, goal, out);
    fk.JntToCart(out, F);
    bool good = Good(target, FromKdl(F));  // scored on the true error, not KDL's code
    for (int a = 0; a < restarts && !good; ++a) {
      seed.data = t.restarts[a];
      lma.CartToJnt(seed, goal, out);
      fk.JntToCart(out, F);
      good = Good(target, FromKdl(F));
    }
    const double us = Since(t0);
    st.Add(us, good);
  }
  st.Report(s);
}

void BM_IkOurs(benchmark::State& s) { RandomOurs(s, kRestarts); }
void BM_IkPeer(benchmark::State& s) { RandomPeer(s, kRestarts); }
void BM_IkSingleOurs(benchmark::State& s) { RandomOurs(s, 0); }
void BM_IkSinglePeer(benchmark::State& s) { RandomPeer(s, 0); }
BENCHMARK(BM_IkOurs)->Name("IK/ours");
BENCHMARK(BM_IkPeer)->Name("IK/peer");
BENCHMARK(BM_IkSingleOurs)->Name("IKsingle/ours");
BENCHMARK(BM_IkSinglePeer)->Name("IKsingle/peer");

// Warm start along the spiral at 1 kHz: one solve per benchmark iteration, cycling the path.
const std::vector<Eigen::Isometry3d>& SpiralPoses() {
  static const std::vector<Eigen::Isometry3d> p = [] {
    std::vector<Eigen::Isometry3d> out;
    ctl::SpiralPath path;
    ctl::CartesianState x;
    for (int k = 0; k <= 8000; ++k) {
      path.Evaluate(k * 1e-3, &x);
      out.push_back(x.pose);
    }
    return out;
  }();
  return p;
}

Eigen::VectorXd SpiralStart() {
  const ArmModel& m = Arm();
  ctl::IkSolver s(m);
  ctl::IkOptions o;
  o.respect_limits = false;
  o.restarts = 30;
  o.tol_position = 1e-12;
  o.tol_rotation = 1e-12;
  return s.Solve(SpiralPoses()[0], (m.LowerLimits() + m.UpperLimits()) / 2, o).q;
}

void PathOurs(benchmark::State& s, ctl::IkSolverType type) {
  const ArmModel& m = Arm();
  const auto& poses = SpiralPoses();
  ctl::IkSolver solver(m);
  ArmData d(m);
  ctl::IkOptions o;
  o.solver = type;
  o.respect_limits = false;
  o.tol_position = kTolPos;
  o.tol_rotation = kTolRot;
  o.max_iterations = type == ctl::IkSolverType::kDls ? kMaxIterations : 5000;
  const Eigen::VectorXd start = SpiralStart();
  Eigen::VectorXd q = start;
  Stats st;
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ % poses.size();
    if (i == 0) q = start;
    const auto t0 = std::chrono::steady_clock::now();
    const ctl::IkResult& r = solver.Solve(poses[i], q, o);
    q = r.q;
    st.Add(Since(t0), Good(poses[i], armlab::TipPose(m, d, q)));
    st.iterations += r.iterations;
  }
  st.Report(s);
}

void BM_PathOurs(benchmark::State& s) { PathOurs(s, ctl::IkSolverType::kDls); }
void BM_PathIgdik(benchmark::State& s) { PathOurs(s, ctl::IkSolverType::kIgdik); }
void BM_PathPeer(benchmark::State& s) {
  const ArmModel& m = Arm();
  const auto& poses = SpiralPoses();
  const KDL::Chain chain = KdlChain(m);
  Eigen::Matrix<double, 6, 1> L;
  L.setOnes();
  KdlEpsilon();
  KDL::ChainIkSolverPos_LMA lma(chain, L, kLmaEps, kMaxIterations, 1e-15);
  KDL::ChainFkSolverPos_recursive fk(chain);
  KDL::JntArray q(m.dof()), out(m.dof());
  const Eigen::VectorXd start = SpiralStart();
  KDL::Frame F;
  Stats st;
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ % poses.size();
    if (i == 0) q.data = start;
    const KDL::Frame goal = ToKdl(poses[i]);
    const auto t0 = std::chrono::steady_clock::now();
    lma.CartToJnt(q, goal, out);
    const double us = Since(t0);
    q = out;
    fk.JntToCart(out, F);
    st.Add(us, Good(poses[i], FromKdl(F)));
  }
  st.Report(s);
}
BENCHMARK(BM_PathOurs)->Name("IKpath/ours");
BENCHMARK(BM_PathPeer)->Name("IKpath/peer");
BENCHMARK(BM_PathIgdik)->Name("IKpath/baseline");

}  // namespace
