// The Disturbances tab: friction, joint torque, noise, model uncertainty, the tip force and the
// mouse perturbation's stiffness. Every value it draws is the session's (Snapshot::disturbance,
// the fields of ui/exchange/disturbance.h); an edit goes out as a command and comes back in the
// next snapshot. It owns what the tab needs between frames: the values shown while a slider is
// dragged, the slider being dragged, whether the hold button is down.
#pragma once

#include <array>
#include <functional>
#include <string>

#include "ui/exchange/snapshot.h"

namespace armlab::ui {

class DisturbancesPanel {
 public:
  // Sends a command (type, index, value) to the loop (the lab's command queue).
  using PostFn = std::function<void(CommandType, int, double)>;
  DisturbancesPanel(PostFn post, std::function<void(const char*)> on_item)
      : post_(std::move(post)), on_item_(std::move(on_item)) {}
  // Draws the tab's contents.
  void Draw(const Snapshot& snap);

 private:
  void Slider(Disturbance d, int* active);  // the field's slider from its declaration
  void DrawTipForce(const Snapshot& snap, int* active);

  static constexpr int kUncertaintyWidget = 1000;
  PostFn post_;
  std::function<void(const char*)> on_item_;   // after a widget worth locating (the widget map)
  std::array<double, kDisturbances> shown_{};  // the snapshot's, or the dragged slider's value
  double uncertainty_shown_ = 0.0;
  int active_ = -1;  // the field being dragged (kUncertaintyWidget: the uncertainty), or -1
  bool force_held_ = false;
};

}  // namespace armlab::ui
