// The run history without a window: runs are kept with what changed, the oldest go but the
// pinned one stays, ghost channels are found by name, and a kept run exports as the headless
// log format.
#include "ui/run_history.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace armlab::ui {
namespace {

// A live history holding `runs` runs of 100 samples each (t from 0 in each), channel 0 = run
// number, channel 1 = t.
SignalHistory Live(int runs) {
  SignalHistory h(2, 1 << 12);
  for (int r = 0; r < runs; ++r) {
    for (int k = 0; k < 100; ++k) {
      const float v[2] = {static_cast<float>(r), static_cast<float>(k * 1e-3)};
      h.Push(k * 1e-3 + r * 1.0, v);  // the live ring is monotonic; each run is a range
    }
  }
  return h;
}

RunDescription Desc(double ndo_on, double coulomb) {
  RunDescription d;
  d.scenario = "paper_spiral.json";
  d.controller = "rbf_ndo";
  d.gains = {{"lambda", 100}, {"ndo_on", ndo_on}};
  d.settings = {{"coulomb_Nm", coulomb}};
  d.metrics = {{"rms_x", 1e-5 * (1 + 100 * (1 - ndo_on))}};
  d.status = "finished";
  return d;
}

TEST(RunHistory, KeepsTheLastRunsAndThePinnedOne) {
  const SignalHistory live = Live(12);
  const std::vector<std::string> ch = {"run", "time_copy"};
  RunHistory hist(8);
  const KeptRun* first = hist.Keep(Desc(1, 2), ch, live, 0, 100);
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->id, 1);
  EXPECT_TRUE(first->changes.empty());
  hist.Pin(1);
  const KeptRun* second = hist.Keep(Desc(0, 2), ch, live, 100, 200);
  ASSERT_NE(second, nullptr);
  ASSERT_EQ(second->changes.size(), 1u);
  EXPECT_EQ(second->changes[0], "ndo_on 1 -> 0");
  for (int r = 2; r < 12; ++r) hist.Keep(Desc(r % 2, 2 + r), ch, live, r * 100, r * 100 + 100);
  EXPECT_EQ(hist.runs().size(), 8u);
  ASSERT_NE(hist.pinned(), nullptr);
  EXPECT_EQ(hist.pinned()->id, 1);  // the oldest, kept because it is pinned
  EXPECT_EQ(hist.runs().back().id, 12);
  EXPECT_EQ(hist.runs().back().changes.back(), "coulomb_Nm 12 -> 13");
  // The pinned trace is the first run's samples with their own times.
  const SignalHistory& g = *hist.pinned()->trace;
  EXPECT_EQ(g.end() - g.begin(), 100u);
  EXPECT_EQ(g.Value(0, g.begin()), 0.f);
  EXPECT_NEAR(g.Time(g.begin() + 50), 0.05, 1e-12);
  EXPECT_EQ(hist.GhostChannel("time_copy"), 1);
  EXPECT_EQ(hist.GhostChannel("nope"), -1);
  EXPECT_EQ(hist.Keep(Desc(1, 2), ch, live, 50, 50), nullptr);  // nothing ran: nothing kept
  hist.Unpin();
  EXPECT_EQ(hist.pinned(), nullptr);
}

TEST(RunHistory, ExportsTheHeadlessLogFormat) {
  const SignalHistory live = Live(1);
  RunHistory hist;
  const KeptRun* r = hist.Keep(Desc(1, 2), {"e_x_m", "tau_1_Nm"}, live, 0, 100);
  ASSERT_NE(r, nullptr);
  const std::string dir =
      (std::filesystem::temp_directory_path() / "armlab_history_export").string();
  std::filesystem::remove_all(dir);
  std::string error;
  ASSERT_TRUE(hist.Export(r->id, dir, &error)) << error;
  std::ifstream csv(dir + "/log.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "time,e_x_m,tau_1_Nm");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 100);
  std::ifstream js(dir + "/metrics.json");
  std::stringstream ss;
  ss << js.rdbuf();
  const auto m = nlohmann::json::parse(ss.str());
  EXPECT_EQ(m["controller"], "rbf_ndo");
  EXPECT_DOUBLE_EQ(m["rms_x"].get<double>(), 1e-5);
  EXPECT_DOUBLE_EQ(m["gains"]["ndo_on"].get<double>(), 1.0);
  EXPECT_FALSE(hist.Export(99, dir, &error));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace armlab::ui
