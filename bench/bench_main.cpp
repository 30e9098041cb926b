// main() of armlab_bench: runs every registered benchmark, then prints, for every benchmark
// "<Group>/<variant>" whose group also has "<Group>/peer" or "<Group>/baseline", the ratio of
// their CPU times measured in this same run (ratios are what to compare across these noisy
// shared machines; manual-time benchmarks count the CPU time they measure themselves).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

namespace {

class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const Run& r : runs) {
      if (r.run_type != Run::RT_Iteration || r.iterations == 0) continue;
      // Manual-time benchmarks (RunProcess: CPU seconds of a child process) report their own
      // time as the real time, under "<name>/manual_time".
      std::string name = r.benchmark_name();
      const std::string manual = "/manual_time";
      const bool is_manual = name.size() > manual.size() &&
                             name.compare(name.size() - manual.size(), manual.size(), manual) == 0;
      if (is_manual) name.resize(name.size() - manual.size());
      const size_t fixed = name.rfind("/iterations:");  // ->Iterations(N) benchmarks
      if (fixed != std::string::npos) name.resize(fixed);
      const double to_ns = 1e9 / benchmark::GetTimeUnitMultiplier(r.time_unit);
      times_[name] = (is_manual ? r.GetAdjustedRealTime() : r.GetAdjustedCPUTime()) * to_ns;
    }
    ConsoleReporter::ReportRuns(runs);
  }

  // Every "<group>/<variant>" against "<group>/peer" and "<group>/baseline" of the same group.
  void PrintRatios() const {
    std::printf("\n%-40s %14s %14s %10s\n", "pair (variant vs peer/baseline)", "variant", "peer",
                "ratio");
    for (const auto& [name, t] : times_) {
      const size_t slash = name.rfind('/');
      if (slash == std::string::npos) continue;
      const std::string group = name.substr(0, slash), variant = name.substr(slash + 1);
      if (variant == "peer" || variant == "baseline") continue;
      for (const char* peer : {"peer", "baseline"}) {
        auto it = times_.find(group + "/" + peer);
        if (it == times_.end()) continue;
        const std::string label = variant == "ours" ? group : group + " (" + variant + ")";
        std::printf("%-40s %11.3f us %11.3f us %9.2fx  (%s / %s)\n", label.c_str(), t / 1e3,
                    it->second / 1e3, t / it->second, variant.c_str(), peer);
      }
    }
  }

 private:
  std::map<std::string, double> times_;  // ns per iteration (CPU)
};

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.PrintRatios();
  benchmark::Shutdown();
  return 0;
}
