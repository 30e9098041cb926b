// The full headless control tick of the paper scenario (reference lookup, measurement, rbf_ndo,
// Bullet plant with the paper's friction, tau_d and tip force, metrics, log row) against a bare
// RK4 plant step without friction, in the same run: Step/ours vs Step/baseline (Step/plant_paper:
// the plant with the scenario's effects alone). Plus the whole 8 s paper scenario, with its
// real-time factor.
#include <benchmark/benchmark.h>

#include <memory>

#include "engine/model/dynamics.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"
#include "engine/sim/session.h"

namespace {

std::string PaperScenario() {
  return std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";
}

void BM_StepOurs(benchmark::State& state) {
  const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(PaperScenario());
  armlab::sim::Session session(scenario);
  for (auto _ : state) {
    if (!session.Step()) {
      state.PauseTiming();
      session.Reset();
      state.ResumeTiming();
      session.Step();
    }
  }
  state.counters["ticks/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StepOurs)->Name("Step/ours");

// The plant alone, configured as the scenario configures it (RK4, 1 ms), stepped with the
// gravity torque of its initial pose: "baseline" bare (no friction, no disturbance: the
// issue's yardstick for the tick), "plant_paper" with the scenario's friction, tau_d and a
// 10 N tip force (the plant's share of Step/ours).
void RunPlantAlone(benchmark::State& state, bool paper_effects) {
  const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(PaperScenario());
  armlab::ArmModel model = armlab::LoadUrdf(scenario.urdf);
  model.gravity = armlab::R7Mapping::Fitted().Gravity();
  armlab::PlantOptions options;
  options.dt = 1.0 / scenario.rates.control_hz;
  options.substeps = scenario.rates.substeps;
  armlab::ParseIntegrator(scenario.rates.integrator, &options.integrator);
  armlab::BulletPlant plant(model, options);
  const int n = model.dof();
  const armlab::sim::Reference ref = armlab::sim::BuildReference(scenario, model);
  if (paper_effects) {
    plant.SetFriction(scenario.disturbances.coulomb_Nm, scenario.disturbances.viscous_Nms);
    plant.SetJointDisturbance(Eigen::VectorXd::Constant(n, 0.4));
    plant.SetFrameWrench(-1, Eigen::Vector3d(0, 0, -10));
  }
  armlab::ArmData data(model);
  const Eigen::VectorXd tau = armlab::GravityTorques(model, data, ref.q[0]);
  plant.Reset(ref.q[0]);
  long k = 0;
  for (auto _ : state) {
    if (++k == 8000) {
      state.PauseTiming();
      plant.Reset(ref.q[0]);
      k = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(plant.Step(tau));
  }
  state.counters["ticks/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_StepBaseline(benchmark::State& state) { RunPlantAlone(state, false); }
void BM_StepPlantPaper(benchmark::State& state) { RunPlantAlone(state, true); }
BENCHMARK(BM_StepPlantPaper)->Name("Step/plant_paper");
BENCHMARK(BM_StepBaseline)->Name("Step/baseline");

// The 8 s paper scenario, stepping only (the reference IK is built once, before timing).
void BM_PaperScenario(benchmark::State& state) {
  const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(PaperScenario());
  armlab::sim::Session session(scenario);
  double rtf = 0.0, rtf_cpu = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    session.Reset();
    state.ResumeTiming();
    session.RunToEnd();
    rtf = session.metrics().real_time_factor;
    rtf_cpu = session.metrics().real_time_factor_cpu;
  }
  state.counters["real_time_factor"] = rtf;          // wall clock
  state.counters["real_time_factor_cpu"] = rtf_cpu;  // thread CPU time (busy machines)
  state.counters["sim_s"] = session.metrics().sim_time_s;
}
BENCHMARK(BM_PaperScenario)
    ->Name("PaperScenario8s/run")
    ->Unit(benchmark::kMillisecond)
    ->Iterations(3);

}  // namespace
