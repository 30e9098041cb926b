// The bare Bullet plant step (one Step() of 1 ms) on the paper's arm. "ours" is the default
// (RK4 over Bullet's articulated-body dynamics); "baseline" is Bullet's own semi-implicit Euler
// step on the same btMultiBody; PlantRK4 "peer" is Bullet's own RK4 (btMultiBodyDynamicsWorld
// with useRK4Integration). PlantStep: free motion; PlantStepPaper: the paper's friction
// (2 sign(qd) + 0.8 qd, stick-slip), tau_d = 0.8 sin(t) and a 10 N tip force.
// PlantFrictionR7f: RK4 with friction (ours: stuck; slide; dantzig: Bullet's solver; paper:
// with tau_d and the tip force too) against the same RK4 step without friction.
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

enum class Effects { kNone, kPaper, kFriction, kFrictionSlide, kFrictionDantzig };

void RunPlant(benchmark::State& state, armlab::Integrator integrator, Effects effects) {
  const bool paper_effects = effects == Effects::kPaper;
  const bool friction = effects != Effects::kNone;
  const armlab::ArmModel model = PaperArm();
  const int n = model.dof();
  armlab::PlantOptions options;
  options.integrator = integrator;
  if (effects == Effects::kFrictionDantzig) {
    options.friction_solver = armlab::FrictionSolver::kDantzig;
  }
  armlab::BulletPlant plant(model, options);
  const Eigen::VectorXd q0 = 0.5 * (model.LowerLimits() + model.UpperLimits());
  armlab::ArmData data(model);
  // Gravity compensation plus a swing, computed once: the bench times the plant alone.
  Eigen::VectorXd tau = armlab::GravityTorques(model, data, q0);
  // 0.05 N m above gravity: under the paper's Fc = 2 every joint sticks; 2.5 N m: all slide.
  tau += Eigen::VectorXd::Constant(n, effects == Effects::kFrictionSlide ? 2.5 : 0.05);
  if (friction) {
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
  }
  if (paper_effects) plant.SetFrameWrench(-1, Eigen::Vector3d(0.0, 0.0, -10.0));
  const long reset_every = effects == Effects::kFrictionSlide ? 200 : 2000;
  Eigen::VectorXd tau_d = Eigen::VectorXd::Zero(n);
  plant.Reset(q0);
  long k = 0;
  for (auto _ : state) {
    if (paper_effects) {
      tau_d.setConstant(0.8 * std::sin(1e-3 * static_cast<double>(k)));
      plant.SetJointDisturbance(tau_d);
    }
    if (!plant.Step(tau) || ++k % reset_every == 0) plant.Reset(q0);
    benchmark::DoNotOptimize(plant.state().q.data());
  }
}

void BM_PlantStepOurs(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kRK4, Effects::kNone);
}
void BM_PlantStepBaseline(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kSemiImplicitEuler, Effects::kNone);
}
void BM_PlantStepPaperOurs(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kRK4, Effects::kPaper);
}
void BM_PlantStepPaperBaseline(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kSemiImplicitEuler, Effects::kPaper);
}
void BM_PlantRk4Peer(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kBulletWorldRK4, Effects::kNone);
}
// The friction's cost on the 6-joint arm: RK4 with the paper's friction (stuck; sliding;
// stuck with Bullet's Dantzig solver; with tau_d and the tip force as well) vs without.
void BM_FrictionOurs(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kRK4, Effects::kFriction);
}
void BM_FrictionSlide(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kRK4, Effects::kFrictionSlide);
}
void BM_FrictionDantzig(benchmark::State& s) {
  RunPlant(s, armlab::Integrator::kRK4, Effects::kFrictionDantzig);
}

BENCHMARK(BM_PlantStepOurs)->Name("PlantStep/ours");
BENCHMARK(BM_PlantStepOurs)->Name("PlantRK4/ours");
BENCHMARK(BM_PlantRk4Peer)->Name("PlantRK4/peer");
BENCHMARK(BM_PlantStepBaseline)->Name("PlantStep/baseline");
BENCHMARK(BM_PlantStepPaperOurs)->Name("PlantStepPaper/ours");
BENCHMARK(BM_PlantStepPaperBaseline)->Name("PlantStepPaper/baseline");
BENCHMARK(BM_PlantStepOurs)->Name("PlantFrictionR7f/baseline");
BENCHMARK(BM_FrictionOurs)->Name("PlantFrictionR7f/ours");
BENCHMARK(BM_FrictionSlide)->Name("PlantFrictionR7f/slide");
BENCHMARK(BM_FrictionDantzig)->Name("PlantFrictionR7f/dantzig");
BENCHMARK(BM_PlantStepPaperOurs)->Name("PlantFrictionR7f/paper");

}  // namespace
