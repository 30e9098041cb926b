// main() of armlab_bench: runs every registered benchmark, then prints, for each pair named
// "<Group>/ours" and "<Group>/peer" (or "<Group>/baseline"), the ratio of their times measured
// in this same run (ratios are what to compare across these noisy shared machines).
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

  void PrintRatios() const {
    std::printf("\n%-34s %14s %14s %10s\n", "pair (ours vs peer)", "ours", "peer", "ratio");
    for (const auto& [name, t] : times_) {
      const std::string suffix = "/ours";
      if (name.size() < suffix.size() ||
          name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) {
        continue;
      }
      const std::string group = name.substr(0, name.size() - suffix.size());
      for (const char* peer : {"/peer", "/baseline"}) {
        auto it = times_.find(group + peer);
        if (it == times_.end()) continue;
        std::printf("%-34s %11.3f us %11.3f us %9.2fx  (%s%s)\n", group.c_str(), t / 1e3,
                    it->second / 1e3, t / it->second, "ours / ", peer + 1);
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
