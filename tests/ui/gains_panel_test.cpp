// The Controller tab's gains as an object of its own (ui/panel_gains.h), in a headless ImGui
// context: a gain-set file written and read back into the live controller, the gains gui.json
// saved restored at the first scene, gui.json's "gains" and "restore_gains" written back, a file
// for another controller applied once the switch is published.
#include <gtest/gtest.h>
#include <imgui.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "headless_imgui.h"
#include "ui/gui_settings.h"
#include "ui/panel_gains.h"

namespace armlab::ui {
namespace {

namespace fs = std::filesystem;

ParamView Gain(const std::string& name, double value) {
  ParamView p;
  p.name = name;
  p.value = value;
  p.min = 0.0;
  p.max = 1000.0;
  p.kind = ParamKind::kReal;
  p.group = "sliding surface";
  return p;
}

// A lab around the panel: its scene, the commands it posts, the widgets it draws.
struct Lab {
  HeadlessImGui context{ImVec2(1280, 800)};
  SceneInfo scene;
  std::vector<Command> posted;
  std::map<std::string, ImVec4> rects;
  fs::path dir;
  std::unique_ptr<GainsPanel> gains;

  Lab() {
    dir =
        fs::temp_directory_path() /
        ("armlab_gains_panel_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
    scene.version = 1;
    scene.model = std::make_shared<const ArmModel>();
    scene.controller_names = {"pd_ndo", "rbf_ndo"};
    scene.params = {Gain("lambda", 8.0), Gain("kv", 40.0), Gain("ndo_c", 25.0)};
    scene.params_version = 7;
    gains = std::make_unique<GainsPanel>(
        scene, dir.string(), [this](const Command& c) { posted.push_back(c); },
        [this](const char* name) {
          const ImVec2 a = ImGui::GetItemRectMin(), b = ImGui::GetItemRectMax();
          rects[name] = ImVec4(a.x, a.y, b.x, b.y);
        },
        [this](const std::string& name, const ImVec4& r) { rects[name] = r; });
  }
  ~Lab() { fs::remove_all(dir); }

  // The loop's snapshot of the live table: controller `c`, paused at t = 0.
  Snapshot Snap(int c) const {
    Snapshot s;
    s.controller = c;
    s.paused = true;
    s.params_version = scene.params_version;
    s.n_params = static_cast<int>(scene.params.size());
    for (size_t i = 0; i < scene.params.size(); ++i) s.param_value[i] = scene.params[i].value;
    return s;
  }
  // One frame of the lab's order: the snapshot in, the gain sets and the table drawn.
  void Frame(const Snapshot& snap) {
    gains->Update(snap, true);
    gains->ApplyPending(true);
    ImGui::NewFrame();
    ImGui::Begin("controller");
    gains->DrawGainSets(snap);
    gains->DrawTable(scene.controller_names[static_cast<size_t>(snap.controller)]);
    ImGui::End();
    ImGui::Render();
  }
  std::map<std::string, double> SetParams() const {
    std::map<std::string, double> m;
    for (const auto& c : posted) {
      if (c.type == CommandType::kSetParam) {
        EXPECT_EQ(c.params_version, scene.params_version) << c.name.data();
        m[c.name.data()] = c.value;
      }
    }
    return m;
  }
};

TEST(GainsPanel, ASavedGainSetReadsBackIntoTheLiveController) {
  Lab lab;
  lab.gains->OnScene(lab.scene, true);
  lab.Frame(lab.Snap(0));
  ASSERT_EQ(lab.gains->params().size(), 3u);
  EXPECT_EQ(lab.gains->gain_set_shown(), "default");
  EXPECT_TRUE(lab.rects.count("param:kv")) << "the gain's widget is in the map";
  EXPECT_TRUE(lab.rects.count("gain_set"));

  const std::string file = (lab.dir / "gains_mine.json").string();
  std::string message;
  ASSERT_TRUE(lab.gains->SaveGainSet(file, &message)) << message;
  EXPECT_EQ(message, "saved 3 gains to " + file);
  const nlohmann::json saved = nlohmann::json::parse(std::ifstream(file));
  EXPECT_EQ(saved.at("controller"), "pd_ndo");
  EXPECT_DOUBLE_EQ(saved.at("gains").at("kv").get<double>(), 40.0);

  // The file edited (kv 55, lambda 9), then loaded: only the gains that differ go out.
  nlohmann::json edited = saved;
  edited["gains"]["kv"] = 55.0;
  edited["gains"]["lambda"] = 9.0;
  std::ofstream(file) << edited.dump();
  ASSERT_TRUE(lab.gains->LoadGainSet(file, &message)) << message;
  EXPECT_EQ(message, "loaded gains from " + file);
  const std::map<std::string, double> want = {{"kv", 55.0}, {"lambda", 9.0}};
  EXPECT_EQ(lab.SetParams(), want);
  EXPECT_EQ(lab.gains->note(), "2 gains of pd_ndo from gains_mine.json");
  EXPECT_DOUBLE_EQ(lab.gains->saved().at("pd_ndo").at("kv"), 55.0);
  lab.Frame(lab.Snap(0));
  EXPECT_EQ(lab.gains->gain_set_shown(), "gains_mine.json") << "the combo names the file";

  std::string bad;
  EXPECT_FALSE(lab.gains->LoadGainSet((lab.dir / "none.json").string(), &bad));
  EXPECT_NE(bad.find("none.json"), std::string::npos) << bad;
}

TEST(GainsPanel, GuiJsonGainsAreRestoredAtTheFirstSceneAndWrittenBack) {
  Lab lab;
  GuiSettings g;
  g.gains["pd_ndo"] = {{"kv", 60.0}, {"unknown_gain", 1.0}};
  g.gains["rbf_ndo"] = {{"lambda", 3.0}};
  lab.gains->Load(g);
  lab.gains->OnScene(lab.scene, true);
  lab.Frame(lab.Snap(0));
  const std::map<std::string, double> want = {{"kv", 60.0}};
  EXPECT_EQ(lab.SetParams(), want) << "the live controller's saved gain, once";
  EXPECT_EQ(lab.gains->note(), "1 gains of pd_ndo from gui.json");
  lab.posted.clear();
  lab.Frame(lab.Snap(0));
  EXPECT_TRUE(lab.SetParams().empty()) << "restored at the first scene only";

  // Written back: the saved sets as they were, the live controller's as its table runs now.
  nlohmann::json j;
  lab.gains->Save(&j);
  EXPECT_EQ(j.at("restore_gains"), true);
  EXPECT_DOUBLE_EQ(j.at("gains").at("rbf_ndo").at("lambda").get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j.at("gains").at("pd_ndo").at("kv").get<double>(), 40.0);
  EXPECT_DOUBLE_EQ(j.at("gains").at("pd_ndo").at("ndo_c").get<double>(), 25.0);
  EXPECT_DOUBLE_EQ(j.at("gains").at("pd_ndo").at("unknown_gain").get<double>(), 1.0);
}

TEST(GainsPanel, RestoreGainsOffRestoresNothingAndIsWrittenBack) {
  Lab lab;
  GuiSettings g;
  g.gains["pd_ndo"] = {{"kv", 60.0}};
  g.restore_gains = false;
  lab.gains->Load(g);
  lab.gains->OnScene(lab.scene, true);
  lab.Frame(lab.Snap(0));
  EXPECT_TRUE(lab.SetParams().empty());
  EXPECT_TRUE(lab.gains->note().empty());
  nlohmann::json j;
  lab.gains->Save(&j);
  EXPECT_EQ(j.at("restore_gains"), false);
  EXPECT_DOUBLE_EQ(j.at("gains").at("pd_ndo").at("kv").get<double>(), 40.0)
      << "the live table's value";
}

TEST(GainsPanel, AFileOfAnotherControllerSwitchesThenAppliesOncePublished) {
  Lab lab;
  lab.gains->OnScene(lab.scene, true);
  lab.Frame(lab.Snap(0));
  const std::string file = (lab.dir / "gains_rbf.json").string();
  std::ofstream(file) << R"({"controller": "rbf_ndo", "gains": {"ndo_c": 30}})";
  std::string message;
  ASSERT_TRUE(lab.gains->LoadGainSet(file, &message)) << message;
  ASSERT_EQ(lab.posted.size(), 1u);
  EXPECT_EQ(lab.posted[0].type, CommandType::kSwitchController);
  EXPECT_EQ(lab.posted[0].index, 1);
  EXPECT_EQ(message, "switching to rbf_ndo, then loading gains from " + file);
  lab.posted.clear();
  lab.Frame(lab.Snap(1));  // the switch shows in the snapshot, its scene not yet published
  EXPECT_TRUE(lab.SetParams().empty());

  lab.scene.version = 2;  // the switch's scene (the lab's reference sees it)
  lab.gains->OnScene(lab.scene, false);
  lab.Frame(lab.Snap(1));
  const std::map<std::string, double> want = {{"ndo_c", 30.0}};
  EXPECT_EQ(lab.SetParams(), want);
  EXPECT_EQ(lab.gains->note(), "1 gains of rbf_ndo from gains_rbf.json");
}

}  // namespace
}  // namespace armlab::ui
