// The full headless control tick (reference lookup, measurement, controller, Bullet plant,
// metrics, log row) against a bare Bullet plant step with the same options, in the same run:
// Step/ours vs Step/baseline. Plus the whole 8 s paper scenario, with its real-time factor.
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

// The plant alone, configured as the scenario configures it (RK4, 1 ms, friction, tau_d, tip
// force), stepped with the gravity torque of its initial pose.
void BM_StepBaseline(benchmark::State& state) {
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
  plant.SetFriction(scenario.disturbances.coulomb_Nm, scenario.disturbances.viscous_Nms);
  plant.SetJointDisturbance(Eigen::VectorXd::Constant(n, 0.4));
  plant.SetFrameWrench(-1, Eigen::Vector3d(0, 0, -10));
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
