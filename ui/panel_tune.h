// The Controller tab's Tune section: a small NLopt run in the background (the app's tuning
// worker, app/loops/tune_worker.h, on a copy of the scenario with the live controller and gains);
// its progress while it runs, then Apply loads the best gains. It owns what the section keeps
// between frames: the worker's view as last drawn, the gains ticked per controller, the budget,
// the run length and Apply's outcome. It starts no thread: without a channel (a build without
// the worker) it says so and offers nothing.
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "ui/exchange/snapshot.h"
#include "ui/exchange/tune_view.h"

namespace armlab::ui {

class TunePanel {
 public:
  // Loads a gain-set file into the live controller, by name, as Load gains does (Apply); false
  // when it cannot, and in *message what it did or why not.
  using LoadGainsFn = std::function<bool(const std::string& path, std::string* message)>;
  // config_dir: where a run writes its best gains (gains_tuned_<controller>.json). on_item:
  // after a widget worth locating (the lab's widget map).
  TunePanel(std::string config_dir, LoadGainsFn load_gains,
            std::function<void(const char*)> on_item)
      : config_dir_(std::move(config_dir)),
        load_gains_(std::move(load_gains)),
        on_item_(std::move(on_item)) {}
  void SetChannel(TuneChannel* channel) { channel_ = channel; }
  const TuneView& view() const { return view_; }  // as the section last drew it
  // Draws the section for the live controller (controller_index into scene.controller_names;
  // none: nothing is drawn) and the gains it runs now.
  void Draw(const SceneInfo& scene, int controller_index, const std::vector<ParamView>& params);

 private:
  void DrawStatus();  // progress, the best gains so far, Apply once a run wrote them

  std::string config_dir_;
  LoadGainsFn load_gains_;
  std::function<void(const char*)> on_item_;
  TuneChannel* channel_ = nullptr;
  TuneView view_;
  std::map<std::string, std::map<std::string, bool>> pick_;  // the gains ticked per controller
  int budget_ = 30;
  double duration_s_ = 0.0;  // 0: the scenario's
  std::string message_;      // Apply's outcome
};

}  // namespace armlab::ui
