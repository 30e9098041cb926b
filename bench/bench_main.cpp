// main() of armlab_bench: runs every registered benchmark, then prints, for every benchmark
// "<Group>/<variant>" whose group also has "<Group>/peer" or "<Group>/baseline", the ratio of
// their CPU times measured in this same run (ratios are what to compare across these noisy
// shared machines).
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
      times_[r.benchmark_name()] = r.GetAdjustedCPUTime();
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
