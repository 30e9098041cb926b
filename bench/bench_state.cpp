// The cost of the GUI loop's snapshot ring (app/lab/state_history.h) on the live tick: the
// paper scenario's full tick with a push every 10 ms of simulated time against the same tick
// without the ring, measured interleaved in the same run (rounds of kBlock ticks of each side
// alternate; each side's figure is the median over the rounds of its CPU time per tick, as
// StepInterleaved in bench_headless.cpp does). StateRing/with_ring carries the ratio to
// StateRing/baseline (target: below 1.05); StateRing/push is one Push alone.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <ctime>
#include <string>
#include <vector>

#include "app/lab/session.h"
#include "app/lab/state_history.h"

namespace {

double CpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

double Median(std::vector<double> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

struct RingCost {
  double with_s = 0.0, without_s = 0.0, push_s = 0.0;
  size_t bytes = 0, snapshots = 0;
};

// One side's block of ticks; a finished run restarts untimed (the ring then starts empty).
double Block(armlab::sim::Session& s, armlab::sim::StateHistory* ring, int ticks) {
  double t0 = CpuSeconds();
  for (int k = 0; k < ticks; ++k) {
    if (!s.Step()) {
      const double paused = CpuSeconds();
      s.Reset();
      t0 += CpuSeconds() - paused;
      s.Step();
    }
    if (ring && ring->Due(s)) ring->Push(s);
  }
  return (CpuSeconds() - t0) / ticks;
}

const RingCost& Measure() {
  static const RingCost result = [] {
    constexpr int kRounds = 151, kBlock = 400;  // 40 pushes per block with the ring
    const armlab::sim::Scenario scenario = armlab::sim::LoadScenario(
        std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json");
    armlab::sim::Session with(scenario), without(scenario);
    armlab::sim::StateHistory ring;
    ring.Configure(with);  // 60 s
    std::vector<double> a, b, push;
    for (int round = 0; round < kRounds; ++round) {
      a.push_back(Block(with, &ring, kBlock));
      b.push_back(Block(without, nullptr, kBlock));
    }
    for (int i = 0; i < 2001; ++i) {
      const double t0 = CpuSeconds();
      ring.Push(with);
      push.push_back(CpuSeconds() - t0);
    }
    RingCost r;
    r.with_s = Median(a);
    r.without_s = Median(b);
    r.push_s = Median(push);
    r.bytes = ring.Bytes();
    r.snapshots = ring.capacity();
    return r;
  }();
  return result;
}

void BM_RingWith(benchmark::State& state) {
  const RingCost& r = Measure();
  for (auto _ : state) state.SetIterationTime(r.with_s);
  state.counters["ratio"] = r.with_s / r.without_s;
  state.counters["ring_MiB"] = static_cast<double>(r.bytes) / (1 << 20);
  state.counters["snapshots"] = static_cast<double>(r.snapshots);
}
void BM_RingWithout(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(Measure().without_s);
}
void BM_RingPush(benchmark::State& state) {
  for (auto _ : state) state.SetIterationTime(Measure().push_s);
}
BENCHMARK(BM_RingWith)->Name("StateRing/with_ring")->UseManualTime()->Iterations(1);
BENCHMARK(BM_RingWithout)->Name("StateRing/baseline")->UseManualTime()->Iterations(1);
BENCHMARK(BM_RingPush)->Name("StateRing/push")->UseManualTime()->Iterations(1);

}  // namespace
