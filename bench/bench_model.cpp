// The analytic model next to KDL on the paper's arm (same URDF, our own URDF -> KDL chain).
#include <benchmark/benchmark.h>

#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <random>

#include "engine/model/dynamics.h"
#include "kdl_chain.h"

namespace {

struct Fixture {
  armlab::ArmModel model;
  armlab::ArmData data;
  KDL::Chain chain;
  KDL::Vector g;
  std::vector<Eigen::VectorXd> qs, qds, qdds;
  std::vector<KDL::JntArray> kqs, kqds, kqdds;  // the same samples for KDL
  Fixture()
      : model(armlab::LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf")),
        data(model),
        chain(armlab::bench::KdlChain(model)),
        g(model.gravity.x(), model.gravity.y(), model.gravity.z()) {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-2, 2);
    for (int k = 0; k < 64; ++k) {
      Eigen::VectorXd a(6), b(6), c(6);
      for (int i = 0; i < 6; ++i) a[i] = u(rng), b[i] = u(rng), c[i] = u(rng);
      qs.push_back(a), qds.push_back(b), qdds.push_back(c);
    }
    for (int k = 0; k < 64; ++k) {
      const size_t uk = static_cast<size_t>(k);
      kqs.emplace_back(6), kqds.emplace_back(6), kqdds.emplace_back(6);
      kqs[uk].data = qs[uk], kqds[uk].data = qds[uk], kqdds[uk].data = qdds[uk];
    }
  }
  static Fixture& Get() {
    static Fixture f;
    return f;
  }
};

void FK_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(armlab::TipPose(f.model, f.data, f.qs[k++ & 63]));
}
void FK_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainFkSolverPos_recursive fk(f.chain);
  KDL::Frame out;
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(fk.JntToCart(f.kqs[k++ & 63], out));
}
void Jacobian_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(armlab::FrameJacobian(f.model, f.data, f.qs[k++ & 63]));
}
void Jacobian_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainJntToJacSolver solver(f.chain);
  KDL::Jacobian jac(6);
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(solver.JntToJac(f.kqs[k++ & 63], jac));
}
void RNEA_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ & 63;
    benchmark::DoNotOptimize(
        armlab::InverseDynamics(f.model, f.data, f.qs[i], f.qds[i], f.qdds[i]));
  }
}
void RNEA_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainIdSolver_RNE rne(f.chain, f.g);
  KDL::JntArray tau(6);
  KDL::Wrenches fext(f.chain.getNrOfSegments(), KDL::Wrench::Zero());
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ & 63;
    benchmark::DoNotOptimize(rne.CartToJnt(f.kqs[i], f.kqds[i], f.kqdds[i], fext, tau));
  }
}
void MassMatrix_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(armlab::MassMatrix(f.model, f.data, f.qs[k++ & 63]));
}
void MassMatrix_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainDynParam dyn(f.chain, f.g);
  KDL::JntSpaceInertiaMatrix M(6);
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(dyn.JntToMass(f.kqs[k++ & 63], M));
}
// Like with like: the vector C(q, qd) qd (Newton-Euler, qdd = 0, no gravity) against KDL's
// JntToCoriolis. The whole matrix C (KDL has none) is its own row, CoriolisMatrix/ours, paired
// with our vector as its baseline.
void Coriolis_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ & 63;
    benchmark::DoNotOptimize(armlab::CoriolisTorques(f.model, f.data, f.qs[i], f.qds[i]));
  }
}
void CoriolisMatrix_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ & 63;
    benchmark::DoNotOptimize(armlab::CoriolisMatrix(f.model, f.data, f.qs[i], f.qds[i]));
  }
}
void Coriolis_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainDynParam dyn(f.chain, f.g);
  KDL::JntArray c(6);
  size_t k = 0;
  for (auto _ : s) {
    const size_t i = k++ & 63;
    benchmark::DoNotOptimize(dyn.JntToCoriolis(f.kqs[i], f.kqds[i], c));
  }
}
void Gravity_ours(benchmark::State& s) {
  auto& f = Fixture::Get();
  size_t k = 0;
  for (auto _ : s)
    benchmark::DoNotOptimize(armlab::GravityTorques(f.model, f.data, f.qs[k++ & 63]));
}
void Gravity_peer(benchmark::State& s) {
  auto& f = Fixture::Get();
  KDL::ChainDynParam dyn(f.chain, f.g);
  KDL::JntArray g(6);
  size_t k = 0;
  for (auto _ : s) benchmark::DoNotOptimize(dyn.JntToGravity(f.kqs[k++ & 63], g));
}

BENCHMARK(FK_ours)->Name("FK/ours");
BENCHMARK(FK_peer)->Name("FK/peer");
BENCHMARK(Jacobian_ours)->Name("Jacobian/ours");
BENCHMARK(Jacobian_peer)->Name("Jacobian/peer");
BENCHMARK(RNEA_ours)->Name("RNEA/ours");
BENCHMARK(RNEA_peer)->Name("RNEA/peer");
BENCHMARK(MassMatrix_ours)->Name("MassMatrix/ours");
BENCHMARK(MassMatrix_peer)->Name("MassMatrix/peer");
BENCHMARK(Coriolis_ours)->Name("Coriolis/ours");
BENCHMARK(Coriolis_peer)->Name("Coriolis/peer");
BENCHMARK(CoriolisMatrix_ours)->Name("CoriolisMatrix/ours");
BENCHMARK(Coriolis_ours)->Name("CoriolisMatrix/baseline");
BENCHMARK(Gravity_ours)->Name("Gravity/ours");
BENCHMARK(Gravity_peer)->Name("Gravity/peer");

}  // namespace
