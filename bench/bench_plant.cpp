// The bare Bullet plant step (one Step() of 1 ms) on the paper's arm. "ours" is the default
// (RK4 over Bullet's articulated-body dynamics); "baseline" is Bullet's own semi-implicit Euler
// step on the same btMultiBody; PlantRK4 "peer" is Bullet's own RK4 (btMultiBodyDynamicsWorld
// with useRK4Integration). PlantStep: free motion; PlantStepPaper: the paper's friction
// (2 sign(qd) + 0.8 qd, stick-slip), tau_d = 0.8 sin(t) and a 10 N tip force.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"

namespace {

armlab::ArmModel PaperArm() {
  armlab::ArmModel model =
      armlab::LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
  model.gravity = armlab::R7Mapping::Fitted().Gravity();
  return model;
}

void RunPlant(benchmark::State& state, armlab::Integrator integrator, bool paper_effects) {
  const armlab::ArmModel model = PaperArm();
  const int n = model.dof();
  armlab::PlantOptions options;
  options.integrator = integrator;
  armlab::BulletPlant plant(model, options);
  const Eigen::VectorXd q0 = 0.5 * (model.LowerLimits() + model.UpperLimits());
  armlab::ArmData data(model);
  // Gravity compensation plus a swing, computed once: the bench times the plant alone.
  Eigen::VectorXd tau = armlab::GravityTorques(model, data, q0);
  tau += Eigen::VectorXd::Constant(n, 0.05);
  if (paper_effects) {
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
    plant.SetFrameWrench(-1, Eigen::Vector3d(0.0, 0.0, -10.0));
  }
  Eigen::VectorXd tau_d = Eigen::VectorXd::Zero(n);
  plant.Reset(q0);
  long k = 0;
  for (auto _ : state) {
    if (paper_effects) {
      tau_d.setConstant(0.8 * std::sin(1e-3 * static_cast<double>(k)));
      plant.SetJointDisturbance(tau_d);
    }
    if (!plant.Step(tau) || ++k % 2000 == 0) plant.Reset(q0);
    benchmark::DoNotOptimize(plant.state().q.data());
  }
}

void BM_PlantStepOurs(benchmark::State& s) { RunPlant(s, armlab::Integrator::kRK4, false); }
void BM_PlantStepBaseline(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kSemiImplicitEuler, false);
}
void BM_PlantStepPaperOurs(benchmark::State& s) { RunPlant(s, armlab::Integrator::kRK4, true); }
void BM_PlantStepPaperBaseline(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kSemiImplicitEuler, true);
}

void BM_PlantRk4Peer(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kBulletWorldRK4, false);
}

BENCHMARK(BM_PlantStepOurs)->Name("PlantStep/ours");
BENCHMARK(BM_PlantStepOurs)->Name("PlantRK4/ours");
BENCHMARK(BM_PlantRk4Peer)->Name("PlantRK4/peer");
BENCHMARK(BM_PlantStepBaseline)->Name("PlantStep/baseline");
BENCHMARK(BM_PlantStepPaperOurs)->Name("PlantStepPaper/ours");
BENCHMARK(BM_PlantStepPaperBaseline)->Name("PlantStepPaper/baseline");

}  // namespace
