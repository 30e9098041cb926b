// The Controller tab's Tune and Frequency sections and its gain offer as objects of their own
// (ui/panel_tune.h, ui/panel_frequency.h, ui/gain_offer_popup.h), drawn in a headless ImGui
// context (no window, no GL) and clicked through ImGui's own input: what they post to their
// worker, what Apply asks of the lab, when the Bode window shows and where, how an offered gain
// set goes out and when a slider's jump is held.
#include <gtest/gtest.h>
#include <imgui.h>

#include <cfloat>
#include <cmath>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "headless_imgui.h"
#include "ui/gain_offer_popup.h"
#include "ui/panel_frequency.h"
#include "ui/panel_tune.h"

namespace armlab::ui {
namespace {

// A headless ImGui context: each frame draws `body` in a window of the display's left half; the
// widgets the body names (its on_item callback) are kept with their rectangles.
class Headless {
 public:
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
    const ImVec2 c = Centre(it->second);
    Frame(body, c, false);
    Frame(body, c, true);
    Frame(body, c, false);
    return true;
  }
  static ImVec2 Centre(const ImVec4& r) { return ImVec2((r.x + r.z) / 2, (r.y + r.w) / 2); }

  std::map<std::string, ImVec4> rects;  // of the last frame

 private:
  HeadlessImGui context_{ImVec2(1280, 800)};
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

// The lab's side of the popup: the gains it was asked to send, the weights' resets.
struct SentGain {
  std::string name;
  double value, ramp_s;
  bool at_reset;
  bool operator==(const SentGain& o) const {
    return name == o.name && value == o.value && ramp_s == o.ramp_s && at_reset == o.at_reset;
  }
};

struct Lab {
  std::vector<SentGain> sent;
  int weight_resets = 0;
  GainOfferPopup::SetGainFn SetGain() {
    return [this](const std::string& name, double value, double ramp_s, bool at_reset) {
      sent.push_back({name, value, ramp_s, at_reset});
    };
  }
  std::function<void()> ResetWeights() {
    return [this] { ++weight_resets; };
  }
};

TEST(GainOfferPopup, PostSendsEachGainAndSaysHow) {
  Headless ui;
  Lab lab;
  GainOfferPopup offer(lab.SetGain(), lab.ResetWeights(), ui.OnItem());
  const GainOfferPopup::Gains gains = {{"lambda", 9.0}, {"kv", 45.0}};
  EXPECT_EQ(offer.Post(gains, false, 0.0, false, "2 gains of rbf_ndo from g.json"),
            "2 gains of rbf_ndo from g.json");
  EXPECT_EQ(lab.sent,
            (std::vector<SentGain>{{"lambda", 9.0, 0.0, false}, {"kv", 45.0, 0.0, false}}));
  lab.sent.clear();
  EXPECT_EQ(offer.Post(gains, false, 0.2, true, "w"), "w, ramped over 0.2 s, weights reset");
  EXPECT_EQ(lab.sent,
            (std::vector<SentGain>{{"lambda", 9.0, 0.2, false}, {"kv", 45.0, 0.2, false}}));
  EXPECT_EQ(lab.weight_resets, 1);
  lab.sent.clear();
  // Held for the reset: not ramped, and the weights wait for the reset too.
  EXPECT_EQ(offer.Post(gains, true, 0.2, true, "w"),
            "w, held for the next reset (which resets the weights)");
  EXPECT_EQ(lab.sent, (std::vector<SentGain>{{"lambda", 9.0, 0.0, true}, {"kv", 45.0, 0.0, true}}));
  EXPECT_EQ(lab.weight_resets, 1);
  EXPECT_EQ(offer.Post(gains, false, 0.0, true, "w"), "w, weights reset");
  EXPECT_EQ(lab.weight_resets, 2);
}

// Issue 21: an offer that opens after the divergence watch warned has "reset the weights"
// ticked (the weights that ran away keep f_hat off after the gains are back); before, unticked.
TEST(GainOfferPopup, AnOfferAfterARunawayResetsTheWeights) {
  Headless ui;
  Lab lab;
  GainOfferPopup offer(lab.SetGain(), lab.ResetWeights(), ui.OnItem());
  GainOfferPopup::Applied applied;
  const auto draw = [&] { offer.Draw(&applied); };
  offer.Offer("2 gains of rbf_ndo from bad.json", {{"kv", 2000.0}}, "bad.json", "rbf_ndo");
  EXPECT_FALSE(offer.resets_weights());
  ui.Frame(draw);
  ASSERT_TRUE(ui.Click("gains_apply_now", draw));
  EXPECT_EQ(lab.weight_resets, 0);
  offer.SetRunaway(true);
  offer.Offer("2 gains of rbf_ndo from def.json", {{"kv", 200.0}}, "def.json", "rbf_ndo");
  EXPECT_TRUE(offer.resets_weights());
  ui.Frame(draw);
  ASSERT_TRUE(ui.Click("gains_apply_now", draw));
  EXPECT_EQ(lab.weight_resets, 1);
  EXPECT_EQ(applied.note, "2 gains of rbf_ndo from def.json, ramped over 0.2 s, weights reset");
}

TEST(GainOfferPopup, AnOfferWaitsForThePickInThePopup) {
  Headless ui;
  Lab lab;
  GainOfferPopup offer(lab.SetGain(), lab.ResetWeights(), ui.OnItem());
  int posted = 0;
  GainOfferPopup::Applied applied;
  const auto draw = [&] { posted += offer.Draw(&applied); };
  ui.Frame(draw);  // nothing offered: no popup
  EXPECT_EQ(ui.rects.count("gains_offer"), 0u);
  offer.Offer("1 gains of rbf_ndo from g.json", {{"kv", 45.0}}, "g.json", "rbf_ndo");
  ui.Frame(draw);  // the popup opens (drawn from the next frame on)
  ASSERT_TRUE(ui.Click("gains_cancel", draw));
  EXPECT_EQ(posted, 0);
  EXPECT_TRUE(lab.sent.empty());
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("gains_offer"), 0u) << "cancel left the popup open";
  offer.Offer("1 gains of rbf_ndo from g.json", {{"kv", 45.0}}, "g.json", "rbf_ndo");
  ui.Frame(draw);
  ASSERT_TRUE(ui.Click("gains_reset_weights", draw));
  ASSERT_TRUE(ui.Click("gains_apply_at_reset", draw));
  EXPECT_EQ(posted, 1);
  EXPECT_EQ(lab.sent, (std::vector<SentGain>{{"kv", 45.0, 0.0, true}}));
  EXPECT_EQ(applied.note,
            "1 gains of rbf_ndo from g.json, held for the next reset (which resets "
            "the weights)");
  EXPECT_EQ(applied.file, "g.json");
  EXPECT_EQ(applied.controller, "rbf_ndo");
  EXPECT_EQ(lab.weight_resets, 0);
  // Apply now ramps over the ramp's time (0.2 s unless set).
  EXPECT_EQ(offer.ramp_s(), 0.2);
  lab.sent.clear();
  offer.Offer("kv 10 -> 45 (x 4.5)", {{"kv", 45.0}}, "", "");
  ui.Frame(draw);
  ASSERT_TRUE(ui.Click("gains_apply_now", draw));
  EXPECT_EQ(posted, 2);
  EXPECT_EQ(lab.sent, (std::vector<SentGain>{{"kv", 45.0, 0.2, false}}));
  EXPECT_EQ(lab.weight_resets, 1);  // the box stays ticked for the next offer
  EXPECT_EQ(applied.note, "kv 10 -> 45 (x 4.5), ramped over 0.2 s, weights reset");
  EXPECT_EQ(applied.file, "");
}

TEST(GainOfferPopup, ASliderJumpPastTwiceIsHeldAndOfferedOnTheRelease) {
  EXPECT_TRUE(GainOfferPopup::IsJump(10.0, 20.5));
  EXPECT_TRUE(GainOfferPopup::IsJump(10.0, 4.9));
  EXPECT_FALSE(GainOfferPopup::IsJump(10.0, 20.0));
  EXPECT_FALSE(GainOfferPopup::IsJump(10.0, 5.0));
  EXPECT_FALSE(GainOfferPopup::IsJump(0.0, 5.0));
  EXPECT_FALSE(GainOfferPopup::IsJump(10.0, std::nan("")));
  Headless ui;
  Lab lab;
  GainOfferPopup offer(lab.SetGain(), lab.ResetWeights(), ui.OnItem());
  // A stand-in for the gain's slider: held while the pointer is down on it. Each frame of a drag
  // moves its value to `to` as the slider would and asks HoldJump what to send.
  double value = 10.0, before = 10.0;
  bool changed = false, running = true;
  std::vector<bool> send;  // HoldJump's answer, frame by frame
  GainOfferPopup::Applied applied;
  const auto draw = [&] {
    ImGui::InvisibleButton("kv", ImVec2(200, 20));
    ui.OnItem()("kv");
    send.push_back(offer.HoldJump("kv", before, value, changed, running));
    offer.Draw(&applied);
  };
  ui.Frame(draw);
  const ImVec2 at = Headless::Centre(ui.rects["kv"]);
  const auto step = [&](double to, bool down) {
    before = value;
    changed = to != value;
    value = to;
    ui.Frame(draw, at, down);
    return send.back();
  };
  step(10.0, true);  // pressed: the drag starts at 10
  EXPECT_TRUE(step(15.0, true)) << "within 2x: sent as it goes";
  EXPECT_FALSE(step(30.0, true)) << "3x the start: held";
  EXPECT_FALSE(step(19.0, true)) << "back within 2x: still held until the release";
  EXPECT_TRUE(step(19.0, false)) << "released within 2x: sent";
  ui.Frame(draw);
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("gains_offer"), 0u) << "a move within 2x was offered";
  // Again, released at 3x the drag's start: not sent, offered.
  step(19.0, true);
  EXPECT_FALSE(step(57.0, true));
  EXPECT_FALSE(step(57.0, false));
  ui.Frame(draw);
  ui.Frame(draw);
  EXPECT_EQ(ui.rects.count("gains_offer"), 1u) << "a 3x jump was not offered";
  ASSERT_TRUE(ui.Click("gains_apply_now", draw));
  EXPECT_EQ(lab.sent, (std::vector<SentGain>{{"kv", 57.0, 0.2, false}}));
  EXPECT_EQ(applied.note, "kv 19 -> 57 (x 3), ramped over 0.2 s");
  // Paused (no run moving): a jump is sent as any move.
  running = false;
  step(57.0, true);
  EXPECT_TRUE(step(500.0, true));
}

}  // namespace
}  // namespace armlab::ui
