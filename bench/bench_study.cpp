// A 64-point Monte Carlo study of the paper scenario (`armlab sweep --sample
// model_uncertainty=uniform:0:1 --samples 64`, the points in forked workers): the CPU of the
// whole study (user + system of the sweep and of every worker it forked, from wait4: the sweep's
// RUSAGE_SELF + RUSAGE_CHILDREN) against the sum of the points' stepping CPU (each
// metrics.json's cpu_time: the session's thread CPU over RunToEnd). Study/ours reports the
// first, Study/baseline the second of the same study (run once), so the ratio printed at the
// end is the study's overhead over its stepping (issue 24: at most 1.12).
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace {

#ifdef ARMLAB_EXE
struct StudyCpu {
  double total_s = 0.0, stepping_s = 0.0;
  int points = 0;
  std::string error;
};

StudyCpu RunStudy(int samples) {
  StudyCpu r;
  const std::string out = "/tmp/armlab_bench_study_" + std::to_string(getpid());
  const std::string scenario =
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json";
  const std::string n = std::to_string(samples);
  std::filesystem::remove_all(out);
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = open("/dev/null", O_WRONLY);
    dup2(null, 1);
    dup2(null, 2);
    execl(ARMLAB_EXE, ARMLAB_EXE, "sweep", "--scenario", scenario.c_str(), "--sample",
          "model_uncertainty=uniform:0:1", "--samples", n.c_str(), "--out", out.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  int status = 0;
  rusage ru{};
  if (pid < 0 || wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) ||
      WEXITSTATUS(status) != 0) {
    r.error = "armlab sweep failed";
    return r;
  }
  auto seconds = [](const timeval& tv) { return tv.tv_sec + 1e-6 * tv.tv_usec; };
  r.total_s = seconds(ru.ru_utime) + seconds(ru.ru_stime);
  for (int i = 0; i < samples; ++i) {
    char dir[32];
    std::snprintf(dir, sizeof dir, "/point_%04d/metrics.json", i);
    std::ifstream in(out + dir);
    try {
      r.stepping_s += nlohmann::json::parse(in).at("cpu_time").get<double>();
      ++r.points;
    } catch (const std::exception&) {
      r.error = std::string("no cpu_time in ") + out + dir;
      break;
    }
  }
  std::filesystem::remove_all(out);
  return r;
}

const StudyCpu& Study64() {
  static const StudyCpu study = RunStudy(64);
  return study;
}

void BM_Study(benchmark::State& state, bool stepping_only) {
  const StudyCpu& s = Study64();
  for (auto _ : state) {
    if (!s.error.empty()) {
      state.SkipWithError(s.error.c_str());
      break;
    }
    state.SetIterationTime(stepping_only ? s.stepping_s : s.total_s);
  }
  state.counters["points"] = s.points;
  state.counters["study_cpu_s"] = s.total_s;
  state.counters["stepping_cpu_s"] = s.stepping_s;
  state.counters["ratio"] = s.stepping_s > 0 ? s.total_s / s.stepping_s : 0.0;
}
void BM_StudyTotal(benchmark::State& state) { BM_Study(state, false); }
void BM_StudyStepping(benchmark::State& state) { BM_Study(state, true); }
BENCHMARK(BM_StudyTotal)
    ->Name("Study/ours")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK(BM_StudyStepping)
    ->Name("Study/baseline")
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
#endif

}  // namespace
