// The Controller tab's gains: the live gain table (one widget per gain by its kind, the values the
// loop acknowledges), the gain set (default, paper, a gains*.json file), Save / Load gains and
// the gains saved per controller (gui.json's "gains" and "restore_gains"), restored at the first
// scene and applied once a switch a loaded file asked for is published. It owns the gain offer
// (ui/gain_offer_popup.h): a gain set or a slider jump while a run is under way waits in it. It
// starts no thread and reads no device: commands go out through the lab's callback.
#pragma once

#include <imgui.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"
#include "ui/gain_offer_popup.h"

namespace armlab::ui {

struct GuiSettings;

class GainsPanel {
 public:
  using Gains = std::map<std::string, double>;  // by name
  // scene: the lab's scene (outlives the panel); post: a command to the loop; on_item: after a
  // widget worth locating; on_rect: a widget's rectangle by name (the gains' "param:NAME", which
  // carry no clip in the widget map); config_dir: where gains*.json are listed.
  GainsPanel(const SceneInfo& scene, std::string config_dir,
             std::function<void(const Command&)> post, std::function<void(const char*)> on_item,
             std::function<void(const std::string&, const ImVec4&)> on_rect);

  // A scene from the loop (before the lab takes it): a new scenario forgets the file its gains
  // came from and the scenario's gains as first seen; the live table is the scene's.
  void OnScene(const SceneInfo& scene, bool new_scenario);
  // Start of a frame, the snapshot's: the first scene restores the gains saved for its
  // controller; the live controller and run time; the applied values as the loop reports them.
  void Update(const Snapshot& snap, bool have_scene);
  // Later in the frame: the gains a loaded file asked for once the switch to its controller is
  // published; the scenario's own gains of the live controller as first seen.
  void ApplyPending(bool have_scene);

  // The gain-set combo, the path, Save / Load gains, the ramp, the notes and the offer's popup.
  void DrawGainSets(const Snapshot& snap);
  // The gains by group, "Reset now" for held ones, Reset weights, Scenario gains (of
  // `controller`, the live one's name).
  void DrawTable(const std::string& controller);
  // File menu: Save gains, Load gains, Restore last gains at start.
  void DrawMenuItems();

  // gui.json: "restore_gains", "gains" (the saved per controller, the live one's as it runs).
  void Load(const GuiSettings& g);
  void Save(nlohmann::json* j) const;

  // A gain-set file ({"controller", "gains"}) into the live controller (a switch first when it
  // is another's); false when it cannot, and in *message what it did or why not.
  bool LoadGainSet(const std::string& path, std::string* message);
  bool SaveGainSet(const std::string& path, std::string* message) const;

  const std::vector<ParamView>& params() const { return params_; }
  int controller() const { return controller_; }  // the snapshot's
  // The note on the last gain set (applied, ramped, held, applied at the reset).
  const std::string& note() const { return restored_note_; }
  // The gain-set combo as drawn: "default", "paper", or the file whose gains were applied.
  const std::string& gain_set_shown() const { return gain_set_shown_; }
  const std::string& message() const { return gains_message_; }           // Save / Load's outcome
  bool offer_resets_weights() const { return offer_->resets_weights(); }  // as the offer shows
  const std::map<std::string, Gains>& saved() const { return saved_gains_; }

 private:
  void Post(CommandType t, int index = 0);
  // By name, for the table the UI drew; ramp_s > 0: ramped there (Command::ramp_s).
  void PostParam(const ParamView& p, double ramp_s = 0.0, bool at_reset = false);
  void SyncParams(const Snapshot& snap);
  void DrawParam(ParamView& p);
  void DrawGainSetChooser(const Snapshot& snap);
  // The gains saved for `controller` (gui.json's, a loaded file's) into the live table;
  // `source` names where they came from in the note. `ask` (a loaded file, Tune > Apply, a
  // switch to a saved set) while a run is under way: they wait in the offer.
  void ApplySavedGains(const std::string& controller, const std::string& source = "gui.json",
                       bool ask = false);
  void GainsFromFile(const std::string& file, const std::string& controller);
  bool LiveController() const;  // controller_ names one of the scene's

  const SceneInfo& scene_;
  std::string config_dir_;
  std::function<void(const Command&)> post_;
  std::function<void(const char*)> on_item_;
  std::function<void(const std::string&, const ImVec4&)> on_rect_;
  // "Apply now or at the next reset": a gain set, or a slider jump past 2x, while a run is under
  // way (t > 0) waits in it until the user picks (ui/gain_offer_popup.h).
  std::unique_ptr<GainOfferPopup> offer_;

  std::vector<ParamView> params_;
  std::string active_param_;                     // the gain widget being dragged (keeps its value)
  std::map<std::string, Gains> saved_gains_;     // per controller
  std::map<std::string, Gains> scenario_gains_;  // as first seen
  std::string restored_note_;
  bool restore_gains_ = true;
  bool scene_params_restored_ = false;
  std::string pending_gains_;         // controller whose saved gains apply once it is active
  std::string pending_gains_source_;  // where pending_gains_ came from (the note)
  uint64_t pending_scene_version_ = 0;
  int controller_ = 0;
  double run_t_ = 0.0;  // the last snapshot's t, 0 while paused: > 0, a run is moving
  // The gain-set file whose gains the controller runs (shown in the gain-set combo), while the
  // controller and the loop's gain set are the ones they were applied over; empty: none.
  struct GainsFrom {
    std::string file, controller, gain_set;
  } gains_from_;
  std::string gain_set_shown_ = "default";
  std::string gains_path_;
  std::string gains_message_;
};

}  // namespace armlab::ui
