// gui.json as data from outside (issue 25 item 1): every broken field is named and keeps its
// default, the rest of the file still applies; the file reader refuses what is not a regular
// file without blocking or reading it; LabUi keeps a broken file as gui.json.bad and reports a
// settings folder it cannot write; the scope draws a bounded picture for any range.
#include "ui/gui_settings.h"

#include <gtest/gtest.h>
#include <imgui.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "broken_gui_settings.h"
#include "headless_imgui.h"
#include "ui/lab_ui.h"
#include "ui/scope.h"

namespace armlab::ui {
namespace {

namespace fs = std::filesystem;

std::string Joined(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& m : v) s += "\n  " + m;
  return s;
}

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

fs::path TempDir(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("armlab_settings_" + std::to_string(getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(GuiSettings, EveryBrokenFieldIsNamedAndKeepsItsDefault) {
  const auto cases = test::BrokenGuiSettings();
  ASSERT_GE(cases.size(), 34u);
  for (const auto& c : cases) {
    std::vector<std::string> messages;
    const GuiSettings s = ParseGuiSettings(c.text, &messages);
    ASSERT_FALSE(messages.empty()) << c.name << ": nothing said about " << c.text;
    bool named = false;
    for (const auto& m : messages) {
      named |= m.find(c.field) != std::string::npos && m.find("default") != std::string::npos;
    }
    EXPECT_TRUE(named) << c.name << ": no message names '" << c.field << "':" << Joined(messages);
    // A range that was refused is not handed to the scope.
    for (const auto& sc : s.scopes) {
      if (sc.min) {
        EXPECT_LT(*sc.min, *sc.max) << c.name;
        EXPECT_TRUE(std::isfinite(*sc.min) && std::isfinite(*sc.max)) << c.name;
      }
    }
  }
}

TEST(GuiSettings, ABadFieldLeavesTheOthersApplied) {
  std::vector<std::string> messages;
  const GuiSettings s = ParseGuiSettings(
      R"({"plot_columns": 9, "fps_cap": 60, "scopes": [{"autoscale": false, "min": 1e38,
          "max": -1e38, "visible": [false, true]}, {"autoscale": false, "min": -2, "max": 3}],
          "gains": {"rbf_ndo": {"kv": "fast", "lambda": 80}}, "window": [10, 20, 1100, 700]})",
      &messages);
  EXPECT_FALSE(s.plot_columns.has_value());
  ASSERT_TRUE(s.fps_cap.has_value());
  EXPECT_EQ(*s.fps_cap, 60);
  ASSERT_EQ(s.scopes.size(), 2u);
  EXPECT_FALSE(s.scopes[0].min.has_value()) << "a reversed range is refused";
  EXPECT_FALSE(s.scopes[0].autoscale.has_value()) << "without its range: autoscale";
  ASSERT_EQ(s.scopes[0].visible.size(), 2u);
  EXPECT_EQ(s.scopes[0].visible[0], std::optional<bool>(false));
  ASSERT_TRUE(s.scopes[1].min.has_value());
  EXPECT_EQ(*s.scopes[1].min, -2.f);
  EXPECT_EQ(*s.scopes[1].max, 3.f);
  EXPECT_EQ(s.scopes[1].autoscale, std::optional<bool>(false));
  EXPECT_EQ(s.gains.at("rbf_ndo").count("kv"), 0u);
  EXPECT_EQ(s.gains.at("rbf_ndo").at("lambda"), 80.0);
  ASSERT_TRUE(s.window.has_value());
  EXPECT_EQ((*s.window)[2], 1100);
  // plot_columns, scopes[0].min and .max (beyond 1e9), kv
  EXPECT_EQ(messages.size(), 4u) << Joined(messages);
}

TEST(GuiSettings, AValidFileGivesEveryFieldWithoutAMessage) {
  std::vector<std::string> messages;
  const GuiSettings s = ParseGuiSettings(
      Slurp(fs::path(ARMLAB_SOURCE_DIR) / "tests/fuzz/corpus/gui_settings/typical.json"),
      &messages);
  EXPECT_TRUE(messages.empty()) << Joined(messages);
  EXPECT_EQ(s.plot_window_s, std::optional<double>(10.0));
  EXPECT_EQ(s.plot_columns, std::optional<int>(3));
  EXPECT_EQ(s.ui_scale, std::optional<double>(1.0));
  EXPECT_EQ(s.last_scenario, std::optional<std::string>("assets/scenarios/paper_spiral.json"));
  EXPECT_EQ(s.welcome_seen, std::optional<bool>(true));
  ASSERT_EQ(s.scopes.size(), 2u);
  EXPECT_EQ(s.scopes[1].min, std::optional<float>(-0.5f));
  EXPECT_EQ(s.gains.at("rbf_ndo").at("kv"), 200.0);
  EXPECT_EQ(s.camera_distance, std::optional<double>(0.95));
}

TEST(GuiSettings, TheReaderRefusesFifosDevicesDirectoriesAndHugeFilesWithoutReading) {
  const fs::path d = TempDir("reader");
  std::vector<std::string> messages;
  bool problem = false;
  ReadGuiSettings((d / "none.json").string(), &messages, &problem);
  EXPECT_FALSE(problem);
  EXPECT_TRUE(messages.empty()) << "a first start is not a problem";
  ASSERT_EQ(mkfifo((d / "fifo.json").c_str(), 0644), 0);
  fs::create_symlink("/dev/zero", d / "zero.json");
  fs::create_directories(d / "dir.json");
  {
    std::ofstream f(d / "huge.json");
    f << "{\"x\": \"" << std::string(GuiSettingsLimits::kMaxFileBytes, 'a') << "\"}";
  }
  for (const char* name : {"fifo.json", "zero.json", "dir.json", "huge.json"}) {
    messages.clear();
    ReadGuiSettings((d / name).string(), &messages, &problem);  // returns: it did not block
    EXPECT_TRUE(problem) << name;
    ASSERT_EQ(messages.size(), 1u) << name << Joined(messages);
    EXPECT_NE(messages[0].find((d / name).string()), std::string::npos) << messages[0];
  }
  fs::remove_all(d);
}

TEST(GuiSettings, ABrokenFileIsKeptAsBadAndTheRestIsSavedAfresh) {
  const fs::path d = TempDir("keep");
  const std::string broken = R"({"scopes":[{"autoscale":false,"min":1e308,"max":1e308}],
                                 "fps_cap": 45})";
  {
    std::ofstream f(d / "gui.json");
    f << broken;
  }
  LabUi lab(HotKeys{}, d.string(), "");
  lab.LoadConfig();
  EXPECT_EQ(lab.fps_cap(), 45) << "the good field applies";
  ASSERT_GE(lab.notices().size(), 2u) << Joined(lab.notices());
  EXPECT_NE(Joined(lab.notices()).find("scopes[0]"), std::string::npos) << Joined(lab.notices());
  EXPECT_NE(Joined(lab.notices()).find("gui.json.bad"), std::string::npos);
  EXPECT_EQ(Slurp(d / "gui.json.bad"), broken) << "the broken file is kept as it was";
  EXPECT_FALSE(fs::exists(d / "gui.json"));
  std::string error;
  ASSERT_TRUE(lab.SaveConfig(&error)) << error;
  const nlohmann::json saved = nlohmann::json::parse(Slurp(d / "gui.json"));
  EXPECT_EQ(saved["fps_cap"], 45);
  EXPECT_EQ(saved["scopes"][0]["autoscale"], true);
  std::vector<std::string> again;
  ParseGuiSettings(saved.dump(), &again);
  EXPECT_TRUE(again.empty()) << "what is saved reads back cleanly:" << Joined(again);
  EXPECT_EQ(Slurp(d / "gui.json.bad"), broken);
  fs::remove_all(d);
}

TEST(GuiSettings, AnUnwritableSettingsFolderIsReportedAtStartAndAtSave) {
  // Root writes into a mode-0555 folder; a folder below a regular file is unwritable for all.
  const fs::path d = TempDir("readonly");
  { std::ofstream f(d / "file"); }
  const fs::path cfg = d / "file" / "armlab";
  LabUi lab(HotKeys{}, cfg.string(), "");
  lab.LoadConfig();
  EXPECT_FALSE(lab.config_writable());
  ASSERT_FALSE(lab.notices().empty());
  EXPECT_NE(lab.notices()[0].find(cfg.string()), std::string::npos) << lab.notices()[0];
  EXPECT_NE(lab.notices()[0].find("not writable"), std::string::npos) << lab.notices()[0];
  std::string error;
  EXPECT_FALSE(lab.SaveConfig(&error));
  EXPECT_NE(error.find((cfg / "gui.json").string()), std::string::npos) << error;
  if (geteuid() != 0) {
    const fs::path ro = d / "ro";
    fs::create_directories(ro);
    fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
    LabUi lab2(HotKeys{}, ro.string(), "");
    lab2.LoadConfig();
    EXPECT_FALSE(lab2.config_writable());
    EXPECT_FALSE(lab2.SaveConfig(&error));
    fs::permissions(ro, fs::perms::owner_all);
  }
  fs::remove_all(d);
}

// One frame of one scope in a headless ImGui context: the vertices it emits.
int ScopeVertices(float lo, float hi, bool autoscale, double window, double t_end) {
  const HeadlessImGui context(ImVec2(800, 600));
  SignalHistory hist(2, 1 << 12);
  for (int k = 0; k < 3000; ++k) {
    const float v[2] = {std::sin(k * 0.01f), k % 7 == 0 ? std::numeric_limits<float>::max() : 0};
    hist.Push(k * 0.001, v);
  }
  ScopeConfig cfg;
  cfg.title = "scope";
  cfg.unit = "mm";
  cfg.series = {{"a", 0, 0xff0000ff, true}, {"b", 1, 0xff00ff00, true}};
  cfg.autoscale = autoscale;
  cfg.fixed_min = lo;
  cfg.fixed_max = hi;
  ScopeView view;
  view.window = window;
  view.t_end = t_end;
  ImGui::NewFrame();
  ImGui::SetNextWindowSize(ImVec2(600, 400));
  ImGui::Begin("w");
  DrawScope("s", cfg, hist, view, ImVec2(560, 300));
  ImGui::End();
  ImGui::Render();
  return ImGui::GetDrawData()->TotalVtxCount;
}

TEST(DrawScope, AnyRangeDrawsABoundedFrame) {
  const float inf = std::numeric_limits<float>::infinity(), nan = std::nanf("");
  const int normal = ScopeVertices(-1.f, 1.f, false, 3.0, 3.0);
  EXPECT_GT(normal, 100);
  struct Case {
    float lo, hi;
    bool autoscale;
    double window, t_end;
  } cases[] = {{inf, inf, false, 3.0, 3.0},         {1e38f, -1e38f, false, 3.0, 3.0},
               {-3e38f, 3e38f, false, 3.0, 3.0},    {nan, nan, false, 3.0, 3.0},
               {1.f, 1.f + 1e-7f, false, 3.0, 3.0}, {0.f, 0.f, false, 3.0, 3.0},
               {-1.f, 1.f, true, 3.0, 3.0},         {-1.f, 1.f, false, std::nan(""), 3.0},
               {-1.f, 1.f, false, 3.0, 1e300},      {-1.f, 1.f, false, 1e-300, 3.0}};
  for (const auto& c : cases) {
    const int n = ScopeVertices(c.lo, c.hi, c.autoscale, c.window, c.t_end);
    std::cout << "range " << c.lo << " .. " << c.hi << " window " << c.window << ": " << n
              << " vertices (a normal frame " << normal << ")\n";
    EXPECT_LT(n, 20 * normal + 20000) << c.lo << " .. " << c.hi;
  }
}

}  // namespace
}  // namespace armlab::ui
