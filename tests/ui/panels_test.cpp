// The Plots, the Runs tab's bookkeeping and their shared live history, without a window: gui.json's
// plot fields read back into the JSON they were saved as, a new run keeps the live samples as a
// run and empties the history, a lesson's A run is pinned, and a channel-count change gives a
// new history that the RunsPanel keeps the next run from (it holds the Plots, not the history).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ui/gui_settings.h"
#include "ui/panel_plots.h"
#include "ui/panel_runs.h"

namespace armlab::ui {
namespace {

namespace fs = std::filesystem;

// The record's scope channels of an arm with `dof` joints, as the loop publishes them.
std::vector<ChannelInfo> Channels(int dof) {
  std::vector<ChannelInfo> ch;
  for (const char* key :
       {"e", "tau", "r", "rho_hat", "rho_lumped", "rho", "f_hat", "f_nominal", "f"}) {
    for (int j = 0; j < dof; ++j)
      ch.push_back({std::string(key) + "_" + std::to_string(j + 1), key, "", j, -1});
  }
  for (int a = 0; a < 3; ++a) ch.push_back({"e_p_" + std::to_string(a), "e_p", "m", -1, a});
  return ch;
}

void PushSamples(Plots& plots, int n, double t0) {
  std::vector<float> v(static_cast<size_t>(plots.history().channels()), 0.f);
  for (int i = 0; i < n; ++i) {
    v[0] = static_cast<float>(i);
    plots.history().Push(t0 + 0.001 * i, v.data());
  }
}

void NoItem(const char*) {}

TEST(PlotsPanel, SavedPlotSettingsReadBackIntoTheSameJson) {
  Plots plots(NoItem);
  plots.OnChannels(Channels(6), 6);
  GuiSettings g;
  g.plot_window_s = 3.0;
  g.plot_columns = 2;
  g.scope_joint = 2;
  GuiScopeSettings s;
  s.autoscale = false;
  s.min = -5.f;
  s.max = 5.f;
  s.visible = {true, false};
  g.scopes = {s};
  plots.Load(g);
  nlohmann::json saved;
  plots.Save(&saved);
  EXPECT_EQ(saved["plot_window_s"], 3.0);
  EXPECT_EQ(saved["plot_columns"], 2);
  EXPECT_EQ(saved["scope_joint"], 2);
  ASSERT_EQ(saved["scopes"].size(), 6u);  // error, Cartesian error, torque, NDO, RBF, r
  EXPECT_EQ(saved["scopes"][0]["autoscale"], false);
  EXPECT_EQ(saved["scopes"][0]["min"], -5.0);
  EXPECT_EQ(saved["scopes"][0]["max"], 5.0);
  EXPECT_EQ(saved["scopes"][0]["visible"].size(), 6u);  // e1 .. e6
  EXPECT_EQ(saved["scopes"][0]["visible"][1], false);
  EXPECT_EQ(saved["scopes"][1]["visible"].size(), 3u);  // x, y, z
  EXPECT_EQ(saved["scopes"][3]["visible"].size(), 3u);  // rho_hat3, rho_lumped3, rho3

  // As gui.json: read by the settings reader into a second Plots, saved again, the same text.
  const fs::path path =
      fs::temp_directory_path() / ("armlab_plots_" + std::to_string(getpid()) + ".json");
  std::ofstream(path) << saved.dump(2);
  std::vector<std::string> messages;
  bool problem = false;
  const GuiSettings read = ReadGuiSettings(path.string(), &messages, &problem);
  fs::remove(path);
  EXPECT_FALSE(problem);
  EXPECT_TRUE(messages.empty()) << messages.front();
  Plots again(NoItem);
  again.OnChannels(Channels(6), 6);
  again.Load(read);
  nlohmann::json resaved;
  again.Save(&resaved);
  EXPECT_EQ(resaved.dump(2), saved.dump(2));
}

TEST(RunsPanel, ANewRunKeepsTheLiveSamplesAsARunAndEmptiesTheHistory) {
  Plots plots(NoItem);
  plots.OnChannels(Channels(6), 6);
  int cleared = 0;
  RunsPanel runs(plots, NoItem, [&] { ++cleared; });
  SceneInfo scene;
  scene.controller_names = {"rbf_ndo"};
  runs.StartRun(1, -1, 0, scene);
  EXPECT_EQ(runs.live_run(), 1u);
  EXPECT_TRUE(runs.history().runs().empty());  // nothing had run
  EXPECT_EQ(cleared, 1);

  PushSamples(plots, 5, 0.0);
  EXPECT_EQ(plots.live_samples(), 5u);
  Snapshot snap;
  snap.run_id = 1;
  ParamView kv;
  kv.name = "kv";
  kv.value = 200.0;
  runs.DescribeRun(snap, scene, 0, {kv});
  EXPECT_EQ(runs.live().controller, "rbf_ndo");
  ASSERT_EQ(runs.live().gains.size(), 1u);
  EXPECT_EQ(runs.live().gains[0].second, 200.0);

  runs.StartRun(2, -1, 0, scene);
  ASSERT_EQ(runs.history().runs().size(), 1u);
  const KeptRun& kept = runs.history().runs().front();
  EXPECT_EQ(kept.d.controller, "rbf_ndo");
  EXPECT_DOUBLE_EQ(kept.d.duration_s, 0.004);  // its last sample's time
  EXPECT_EQ(kept.trace->end() - kept.trace->begin(), 5u);
  EXPECT_EQ(kept.channels, plots.ChannelNames());
  EXPECT_EQ(runs.history().pinned_id(), 0);  // not a lesson's
  EXPECT_EQ(plots.live_samples(), 0u);
  EXPECT_EQ(cleared, 2);
}

TEST(RunsPanel, ALessonsARunIsPinnedWhenItsBRunStarts) {
  Plots plots(NoItem);
  plots.OnChannels(Channels(6), 6);
  RunsPanel runs(plots, NoItem, [] {});
  SceneInfo scene;
  scene.controller_names = {"rbf_ndo"};
  LessonInfo lesson;
  lesson.name = "ndo";
  lesson.label_a = "observer on";
  lesson.label_b = "observer off";
  scene.lessons = {lesson};
  runs.StartRun(1, 0, 0, scene);
  PushSamples(plots, 3, 0.0);
  runs.StartRun(2, 0, 1, scene);
  ASSERT_EQ(runs.history().runs().size(), 1u);
  const KeptRun& a = runs.history().runs().front();
  EXPECT_EQ(a.d.label, "lesson ndo A: observer on");
  EXPECT_EQ(runs.history().pinned_id(), a.id);
  EXPECT_EQ(runs.live().label, "lesson ndo B: observer off");
}

TEST(PlotsPanel, AChannelCountChangeGivesANewHistoryTheRunsPanelKeepsFrom) {
  Plots plots(NoItem);
  plots.OnChannels(Channels(6), 6);
  RunsPanel runs(plots, NoItem, [] {});
  runs.StartRun(1, -1, 0, SceneInfo{});
  PushSamples(plots, 4, 0.0);
  EXPECT_FALSE(plots.NeedsNewHistory(Channels(6)));
  ASSERT_TRUE(plots.NeedsNewHistory(Channels(7)));
  runs.EndRun();  // as LabUi::OnScene: the run so far is kept before its channels go
  plots.OnChannels(Channels(7), 7);
  EXPECT_EQ(plots.history().channels(), static_cast<int>(Channels(7).size()));
  PushSamples(plots, 2, 0.0);
  runs.EndRun();
  ASSERT_EQ(runs.history().runs().size(), 2u);
  EXPECT_EQ(runs.history().runs()[0].trace->channels(), static_cast<int>(Channels(6).size()));
  EXPECT_EQ(runs.history().runs()[1].trace->channels(), static_cast<int>(Channels(7).size()));
  EXPECT_EQ(runs.history().runs()[1].trace->end(), 2u);
}

}  // namespace
}  // namespace armlab::ui
