// `armlab freqresp`'s measurement (app/lab/freqresp.h) as the command runs it on the paper
// scenario: ctc, a held pose, friction / tau_d / the step off, joint 2, 0.5-100 Hz, 2 + 8
// windows of 2 s and the linearity check at half the amplitude (40 s of simulation). The
// issue's target: under 60 s of CPU; the counter `of_target` is the CPU time / 60 s.
#include <benchmark/benchmark.h>

#include <string>

#include "app/lab/freqresp.h"

namespace {

void BM_FreqRespCtc(benchmark::State& state) {
  const armlab::sim::Scenario sc = armlab::sim::LoadScenario(
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json",
      {"controller.name=ctc", "disturbances.friction.coulomb_Nm=0",
       "disturbances.friction.viscous_Nms=0", "disturbances.joint_torque.amplitude_Nm=0",
       "disturbances.ee_force_step.magnitude_N=0"});
  armlab::sim::FreqRespSpec spec;
  spec.joint = 2;
  double cpu = 0.0;
  for (auto _ : state) {
    const armlab::sim::FreqRespResult r = armlab::sim::MeasureFrequencyResponse(sc, spec);
    benchmark::DoNotOptimize(r.lines.data());
    cpu = r.cpu_s;
  }
  state.counters["cpu_s"] = cpu;
  state.counters["of_target"] = cpu / 60.0;
}
BENCHMARK(BM_FreqRespCtc)
    ->Name("FreqResp/ctc_0.5_100Hz")
    ->Iterations(2)
    ->Unit(benchmark::kMillisecond);

}  // namespace
