// The Controller tab's Tune and Frequency sections as objects of their own (ui/panel_tune.h,
// ui/panel_frequency.h), drawn in a headless ImGui context (no window, no GL) and clicked through
// ImGui's own input: what they post to their worker, what Apply asks of the lab, when the Bode
// window shows and where.
#include <gtest/gtest.h>
#include <imgui.h>

#include <cfloat>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "ui/panel_frequency.h"
#include "ui/panel_tune.h"

namespace armlab::ui {
namespace {

// A headless ImGui context: each frame draws `body` in a window that fills the display; the
// widgets the body names (its on_item callback) are kept with their rectangles.
class Headless {
 public:
  Headless() {
    ImGui::CreateContext();
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(1280, 800);
    io.DeltaTime = 1.f / 60.f;
    io.IniFilename = nullptr;
    unsigned char* px = nullptr;
    int w = 0, h = 0;
    io.Fonts->GetTexDataAsRGBA32(&px, &w, &h);
  }
  ~Headless() { ImGui::DestroyContext(); }
  Headless(const Headless&) = delete;
  Headless& operator=(const Headless&) = delete;

  std::function<void(const char*)> OnItem() {
    return [this](const char* name) {
      const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
      rects[name] = ImVec4(a.x, a.y, b.x, b.y);
    };
  }
  // One frame, the pointer at `at` (none: off the display) with its button down or up.
  void Frame(const std::function<void()>& body, ImVec2 at = ImVec2(-FLT_MAX, -FLT_MAX),
             bool down = false) {
    ImGuiIO& io = ImGui::GetIO();
    io.MousePos = at;
    io.MouseDown[0] = down;
    rects.clear();
    ImGui::NewFrame();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(640, 800));
    ImGui::Begin("panel", nullptr,
                 ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                     ImGuiWindowFlags_NoSavedSettings);
    body();
    ImGui::End();
    ImGui::Render();
  }
  // Draws a frame, then clicks the widget `name` as drawn there (hover, press, release); false
  // when the frame did not draw it.
  bool Click(const std::string& name, const std::function<void()>& body) {
    Frame(body);
    const auto it = rects.find(name);
    if (it == rects.end()) return false;
    const ImVec2 c((it->second.x + it->second.z) / 2, (it->second.y + it->second.w) / 2);
    Frame(body, c, false);
    Frame(body, c, true);
    Frame(body, c, false);
    return true;
  }

  std::map<std::string, ImVec4> rects;  // of the last frame
};

ParamView Gain(const std::string& name, double value, ParamKind kind = ParamKind::kReal) {
  ParamView p;
  p.name = name;
  p.value = value;
  p.min = 0.0;
  p.max = 1000.0;
  p.kind = kind;
  return p;
}

struct FakeTune : TuneChannel {
  std::vector<TuneCommand> posted;
  TuneView view;
  void Post(const TuneCommand& c) override { posted.push_back(c); }
  void CopyView(TuneView* out) override { *out = view; }
};

struct FakeFreq : FreqChannel {
  std::vector<FreqCommand> posted;
  FreqView view;
  void Post(const FreqCommand& c) override { posted.push_back(c); }
  void CopyView(FreqView* out) override { *out = view; }
};

struct Live {
  SceneInfo scene;
  std::vector<ParamView> params;
  Live() {
    scene.scenario_path = "/lab/scenarios/circle.json";
    scene.controller_names = {"pd_ndo", "rbf_ndo"};
    params = {Gain("lambda", 8.0), Gain("kv", 40.0), Gain("ndo_c", 25.0), Gain("k_robust", 3.0),
              Gain("adapt", 1.0, ParamKind::kBool)};
  }
};

std::vector<std::pair<std::string, double>> GainsOf(const std::vector<ParamView>& params) {
  std::vector<std::pair<std::string, double>> g;
  for (const auto& p : params) g.emplace_back(p.name, p.value);
  return g;
}

TEST(TunePanel, StartPostsTheLiveGainsWithTheDefaultThreeTicked) {
  Headless ui;
  FakeTune worker;
  worker.view.message = "idle";
  int loads = 0;
  TunePanel tune(
      "/cfg", [&](const std::string&, std::string*) { return ++loads > 0; }, ui.OnItem());
  tune.SetChannel(&worker);
  Live live;
  const auto draw = [&] {
    ImGui::SetNextItemOpen(true);
    tune.Draw(live.scene, 1, live.params);
  };
  ASSERT_TRUE(ui.Click("tune_start", draw));
  ASSERT_EQ(worker.posted.size(), 1u);
  const TuneCommand& c = worker.posted[0];
  EXPECT_EQ(c.type, TuneCommandType::kStart);
  EXPECT_EQ(c.scenario, "/lab/scenarios/circle.json");
  EXPECT_EQ(c.controller, "rbf_ndo");
  EXPECT_EQ(c.gains, GainsOf(live.params));
  EXPECT_EQ(c.tune, (std::vector<std::string>{"lambda", "kv", "ndo_c"}));
  EXPECT_EQ(c.budget, 30);
  EXPECT_EQ(c.duration_s, 0.0);
  EXPECT_EQ(c.out, "/cfg/gains_tuned_rbf_ndo.json");
  EXPECT_EQ(tune.view().message, "idle");  // the worker's view, as the section drew it
  EXPECT_EQ(loads, 0);
  // The ticks are the controller's: one unticked for rbf_ndo, pd_ndo still has the three.
  ASSERT_TRUE(ui.Click("tune_gains", draw));  // opens the list of gains
  ASSERT_TRUE(ui.Click("tune_gain:kv", draw));
  ASSERT_TRUE(ui.Click("tune_start", draw));
  ASSERT_EQ(worker.posted.size(), 2u);
  EXPECT_EQ(worker.posted[1].tune, (std::vector<std::string>{"lambda", "ndo_c"}));
  const auto draw_pd = [&] {
    ImGui::SetNextItemOpen(true);
    tune.Draw(live.scene, 0, live.params);
  };
  ASSERT_TRUE(ui.Click("tune_start", draw_pd));
  ASSERT_EQ(worker.posted.size(), 3u);
  EXPECT_EQ(worker.posted[2].controller, "pd_ndo");
  EXPECT_EQ(worker.posted[2].tune, (std::vector<std::string>{"lambda", "kv", "ndo_c"}));
  EXPECT_EQ(worker.posted[2].out, "/cfg/gains_tuned_pd_ndo.json");
}

TEST(TunePanel, StartIsOfferedOnlyWithAWorkerAScenarioAndALiveController) {
  Headless ui;
  FakeTune worker;
  TunePanel tune(
      "/cfg", [](const std::string&, std::string*) { return true; }, ui.OnItem());
  Live live;
  int controller = 1;
  const auto draw = [&] {
    ImGui::SetNextItemOpen(true);
    tune.Draw(live.scene, controller, live.params);
  };
  ui.Frame(draw);  // no worker: the section says so and offers nothing
  EXPECT_EQ(ui.rects.count("tune_header"), 1u);
  EXPECT_EQ(ui.rects.count("tune_start"), 0u);
  tune.SetChannel(&worker);
  live.scene.scenario_path.clear();  // disabled: nothing posted
  ASSERT_TRUE(ui.Click("tune_start", draw));
  EXPECT_TRUE(worker.posted.empty());
  live.scene.scenario_path = "/lab/scenarios/circle.json";
  controller = 2;  // not one of the scene's: no section at all
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("tune_header"), 0u);
  worker.view.running = true;  // a run under way: Start waits, Cancel posts
  controller = 1;
  ASSERT_TRUE(ui.Click("tune_start", draw));
  EXPECT_TRUE(worker.posted.empty());
  ASSERT_TRUE(ui.Click("tune_cancel", draw));
  ASSERT_EQ(worker.posted.size(), 1u);
  EXPECT_EQ(worker.posted[0].type, TuneCommandType::kCancel);
}

TEST(TunePanel, ApplyLoadsTheTunedFileThroughTheLab) {
  Headless ui;
  FakeTune worker;
  worker.view.run = 1;
  worker.view.done = true;
  worker.view.evaluations = worker.view.budget = 30;
  worker.view.best_objective = 1e-6;
  worker.view.default_objective = 4e-6;
  worker.view.names = {"lambda", "kv"};
  worker.view.best_gains = {9.5, 42.0};
  worker.view.gains_file = "/cfg/gains_tuned_rbf_ndo.json";
  std::vector<std::string> loaded;
  TunePanel tune(
      "/cfg",
      [&](const std::string& path, std::string* message) {
        loaded.push_back(path);
        *message = "loaded gains from " + path;
        return true;
      },
      ui.OnItem());
  tune.SetChannel(&worker);
  Live live;
  const auto draw = [&] {
    ImGui::SetNextItemOpen(true);
    tune.Draw(live.scene, 1, live.params);
  };
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("tune_progress"), 1u);
  EXPECT_EQ(ui.rects.count("tune_status"), 1u);
  ASSERT_TRUE(ui.Click("tune_apply", draw));
  EXPECT_EQ(loaded, (std::vector<std::string>{"/cfg/gains_tuned_rbf_ndo.json"}));
  EXPECT_TRUE(worker.posted.empty());
  worker.view.done = false;  // a new run started: no Apply
  worker.view.running = true;
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("tune_apply"), 0u);
}

FreqCurve Curve(const std::string& label) {
  FreqCurve c;
  c.label = label;
  c.f_Hz = {1.0, 3.0, 10.0, 30.0};
  c.gain = {0.01, 0.03, 0.1, 0.2};
  c.phase_deg = {80, 60, 30, 10};
  c.coherence = {0.99, 0.98, 0.95, 0.7};
  c.status = "finished";
  return c;
}

TEST(FrequencyPanel, MeasurePostsTheLiveGainsAndOpensTheBodeWindow) {
  Headless ui;
  FakeFreq worker;
  FrequencyPanel freq("/lab/scenarios", ui.OnItem());
  freq.SetChannel(&worker);
  Live live;
  const ImVec4 view(640, 20, 1280, 800);  // the 3D view: display pixels x0 y0 x1 y1
  const auto draw = [&] {
    freq.Update();
    ImGui::SetNextItemOpen(true);
    freq.DrawSection(live.scene, 1, live.params, 6);
    freq.DrawWindow(view, false);
  };
  worker.view.curves = {Curve("rbf_ndo, joint 2")};  // results, but the window is not open yet
  ui.Frame(draw);
  EXPECT_FALSE(freq.plot_shown());
  ASSERT_TRUE(ui.Click("freq_start", draw));
  ASSERT_EQ(worker.posted.size(), 1u);
  const FreqCommand& c = worker.posted[0];
  EXPECT_EQ(c.type, FreqCommandType::kMeasure);
  EXPECT_EQ(c.scenario, "/lab/scenarios/circle.json");
  EXPECT_EQ(c.controller, "rbf_ndo");
  EXPECT_EQ(c.gains, GainsOf(live.params));
  EXPECT_EQ(c.input, FreqInput::kJointTorque);
  EXPECT_EQ(c.joint, 2);
  EXPECT_EQ(c.f_lo_Hz, 0.5);
  EXPECT_EQ(c.f_hi_Hz, 100.0);
  EXPECT_TRUE(c.hold);
  // Measure opened the window: over the 3D view's top right, 8 px in, the section's plot in it.
  EXPECT_TRUE(freq.plot_shown());
  EXPECT_EQ(freq.view().curves.size(), 1u);
  const ImVec4 r = freq.window_rect();
  EXPECT_FLOAT_EQ(r.z, view.z - 8.f);
  EXPECT_FLOAT_EQ(r.y, view.y + 8.f);
  EXPECT_GE(r.x, view.x);
  EXPECT_EQ(ui.rects.count("freq_plot"), 1u);
  EXPECT_EQ(ui.rects.count("freq_curve:0"), 1u);
  // Hidden panels hide it; the plot checkbox closes it.
  ui.Frame([&] { freq.DrawWindow(view, true); });
  EXPECT_FALSE(freq.plot_shown());
  ASSERT_TRUE(ui.Click("freq_show_plot", draw));
  EXPECT_FALSE(freq.plot_shown());
}

TEST(FrequencyPanel, LessonItemStartsTheLessonOnTheScenarioBesideTheScenarios) {
  Headless ui;
  FakeFreq worker;
  FrequencyPanel freq("/lab/scenarios", ui.OnItem());
  bool started = false;
  const auto draw = [&] {
    freq.Update();
    started = freq.DrawLessonItem() || started;
  };
  worker.view.lesson_title = "Observer bandwidth";
  worker.view.lesson_scenario = "scenarios/lesson_bandwidth.json";
  ui.Frame(draw);  // no worker: no item
  EXPECT_EQ(ui.rects.count("lesson:bandwidth"), 0u);
  freq.SetChannel(&worker);
  worker.view.running = true;  // a measurement under way: the item is there, disabled
  ASSERT_TRUE(ui.Click("lesson:bandwidth", draw));
  EXPECT_FALSE(started);
  EXPECT_TRUE(worker.posted.empty());
  worker.view.running = false;
  ASSERT_TRUE(ui.Click("lesson:bandwidth", draw));
  EXPECT_TRUE(started);
  ASSERT_EQ(worker.posted.size(), 1u);
  EXPECT_EQ(worker.posted[0].type, FreqCommandType::kLesson);
  EXPECT_EQ(worker.posted[0].scenario, "/lab/scenarios/lesson_bandwidth.json");
  // The lesson opened the Bode window.
  worker.view.curves = {Curve("observer on")};
  ui.Frame([&] {
    freq.Update();
    freq.DrawWindow(ImVec4(640, 20, 1280, 800), false);
  });
  EXPECT_TRUE(freq.plot_shown());
}

}  // namespace
}  // namespace armlab::ui
