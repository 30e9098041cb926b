// The full headless control tick of the paper scenario (reference lookup, measurement, rbf_ndo,
// Bullet plant with the paper's friction, tau_d and tip force, metrics, log row) against a bare
// RK4 plant step without friction, in the same run: Step/ours vs Step/baseline (Step/plant_paper:
// the plant with the scenario's effects alone). Plus the whole 8 s paper scenario, with its
// real-time factor.
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "app/lab/session.h"
#include "engine/model/dynamics.h"
#include "engine/plant/bullet_plant.h"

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

// The plant alone, configured as the scenario configures it (RK4, 1 ms), held with the
// gravity torque of the reference's initial pose.
struct PlantAlone {
  explicit PlantAlone(const armlab::sim::Scenario& scenario)
      : model(armlab::sim::LoadScenarioModel(scenario)), plant(model, OptionsFor(scenario)) {
    const armlab::sim::Reference ref = armlab::sim::BuildReference(scenario, model);
    q0 = ref.q[0];
    armlab::ArmData data(model);
    tau = armlab::GravityTorques(model, data, q0);
    plant.Reset(q0);
  }
  static armlab::PlantOptions OptionsFor(const armlab::sim::Scenario& scenario) {
    armlab::PlantOptions o;
    o.dt = 1.0 / scenario.rates.control_hz;
    o.substeps = scenario.rates.substeps;
    armlab::ParseIntegrator(scenario.rates.integrator, &o.integrator);
    return o;
  }
  armlab::ArmModel model;
  armlab::BulletPlant plant;
  Eigen::VectorXd q0, tau;
};

// "baseline" bare (no friction, no disturbance: the yardstick for the tick),
// "plant_paper" with the scenario's friction, tau_d and a 10 N tip force (the plant's share of
// Step/ours).
void RunPlantAlone(benchmark::State& state, bool paper_effects) {
  const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(PaperScenario());
  PlantAlone p(scenario);
  if (paper_effects) {
    p.plant.SetFriction(scenario.disturbances.coulomb_Nm, scenario.disturbances.viscous_Nms);
    p.plant.SetJointDisturbance(Eigen::VectorXd::Constant(p.model.dof(), 0.4));
    p.plant.SetFrameWrench(-1, Eigen::Vector3d(0, 0, -10));
  }
  long k = 0;
  for (auto _ : state) {
    if (++k == 8000) {
      state.PauseTiming();
      p.plant.Reset(p.q0);
      k = 0;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(p.plant.Step(p.tau));
  }
  state.counters["ticks/s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
void BM_StepBaseline(benchmark::State& state) { RunPlantAlone(state, false); }
void BM_StepPlantPaper(benchmark::State& state) { RunPlantAlone(state, true); }
BENCHMARK(BM_StepPlantPaper)->Name("Step/plant_paper");
BENCHMARK(BM_StepBaseline)->Name("Step/baseline");

// The same pair measured interleaved, for machines whose speed drifts (shared hosts: the two
// rows above, timed one after the other, moved by up to 30 % between runs here). Rounds of
// kBlock ticks of the full tick and kBlock bare steps alternate; each side's time is the median
// over the rounds of its CPU time per tick (CLOCK_THREAD_CPUTIME_ID), so a slow spell of the
// host lands on both sides of the round it falls in. Reported as StepInterleaved/ours and
// StepInterleaved/baseline (manual time: the median per tick).
struct Interleaved {
  double ours_s = 0.0, baseline_s = 0.0;
};
double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
const Interleaved& MeasureInterleaved() {
  static const Interleaved result = [] {
    constexpr int kRounds = 201, kBlock = 400;
    const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(PaperScenario());
    armlab::sim::Session session(scenario);
    PlantAlone p(scenario);
    std::vector<double> ours, base;
    long plant_ticks = 0;
    for (int round = 0; round < kRounds; ++round) {
      double t0 = ThreadCpuSeconds();
      for (int k = 0; k < kBlock; ++k) {
        if (!session.Step()) {  // the run's end: restart untimed
          const double paused = ThreadCpuSeconds();
          session.Reset();
          t0 += ThreadCpuSeconds() - paused;
          session.Step();
        }
      }
      ours.push_back((ThreadCpuSeconds() - t0) / kBlock);
      if (plant_ticks + kBlock > 8000) {  // as Step/baseline: the bare arm restarts every 8 s
        p.plant.Reset(p.q0);
        plant_ticks = 0;
      }
      t0 = ThreadCpuSeconds();
      for (int k = 0; k < kBlock; ++k) benchmark::DoNotOptimize(p.plant.Step(p.tau));
      base.push_back((ThreadCpuSeconds() - t0) / kBlock);
      plant_ticks += kBlock;
    }
    auto median = [](std::vector<double> v) {
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      return v[v.size() / 2];
    };
    return Interleaved{median(ours), median(base)};
  }();
  return result;
}
void BM_StepInterleavedOurs(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(MeasureInterleaved().ours_s);
}
void BM_StepInterleavedBaseline(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(MeasureInterleaved().baseline_s);
}
BENCHMARK(BM_StepInterleavedOurs)->Name("StepInterleaved/ours")->UseManualTime()->Iterations(1);
BENCHMARK(BM_StepInterleavedBaseline)
    ->Name("StepInterleaved/baseline")
    ->UseManualTime()
    ->Iterations(1);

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

#ifdef ARMLAB_EXE
// The whole `armlab run` process on the paper scenario with its CSV log and SVG plots (user +
// system CPU of the child, from wait4) against the stepping CPU that same run reports
// (metrics.json cpu_time: the session's thread CPU over RunToEnd). RunProcess/ours vs
// RunProcess/baseline: each iteration is one child run.
void RunArmlab(benchmark::State& state, bool stepping_only) {
  const std::string out = "/tmp/armlab_bench_run_" + std::to_string(getpid());
  const std::string scenario = PaperScenario();
  for (auto _ : state) {
    std::filesystem::remove_all(out);
    const pid_t pid = fork();
    if (pid == 0) {
      const int null = open("/dev/null", O_WRONLY);
      dup2(null, 1);
      dup2(null, 2);
      execl(ARMLAB_EXE, ARMLAB_EXE, "run", "--scenario", scenario.c_str(), "--out", out.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    int status = 0;
    rusage ru{};
    if (pid < 0 || wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) ||
        WEXITSTATUS(status) != 0) {
      state.SkipWithError("armlab run failed");
      break;
    }
    auto seconds = [](const timeval& tv) { return tv.tv_sec + 1e-6 * tv.tv_usec; };
    const double process = seconds(ru.ru_utime) + seconds(ru.ru_stime);
    std::ifstream in(out + "/metrics.json");
    const double stepping = nlohmann::json::parse(in).at("cpu_time").get<double>();
    state.SetIterationTime(stepping_only ? stepping : process);
    state.counters["process_cpu_s"] = process;
    state.counters["stepping_cpu_s"] = stepping;
  }
  std::filesystem::remove_all(out);
}
void BM_RunProcess(benchmark::State& state) { RunArmlab(state, false); }
void BM_RunStepping(benchmark::State& state) { RunArmlab(state, true); }
BENCHMARK(BM_RunProcess)
    ->Name("RunProcess/ours")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
BENCHMARK(BM_RunStepping)
    ->Name("RunProcess/baseline")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(5);
#endif

}  // namespace
