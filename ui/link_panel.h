// The robot-link panel: draws the link's state (a LinkView from app/gui's LinkLoop) and posts
// LinkCommands (connect to the real arm's controller board or its emulator, servo, Mirror /
// Execute / Monitor, clear alarm); measured vs desired joints in a scope; a ghost arm of the
// measured joints. It owns no device and starts no thread: without a channel (a build without
// the link) it says so and offers nothing.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "ui/exchange/link_view.h"
#include "ui/exchange/snapshot.h"
#include "ui/scope.h"

namespace armlab::ui {

class LinkPanel {
 public:
  LinkPanel();
  void SetChannel(LinkChannel* channel) { channel_ = channel; }
  // Draws the panel's contents (inside a tab of the controls window).
  void Draw(const SceneInfo& scene);
  // Called every frame: copies the link's view, appends its samples to the scope history.
  void Update();
  // Measured joints for the ghost arm of a model with dof joints (6: the D-H joints, 7: the
  // real arm's); false when none (not connected).
  bool Ghost(int dof, Eigen::VectorXd* q) const;
  const LinkView& view() const { return view_; }
  bool available() const { return channel_ != nullptr; }
  // "disconnected", "connected", "enabled", "alarm", "hung up" (link::ToString), or "none".
  std::string state() const { return channel_ ? view_.state : "none"; }
  // Called with a name after drawing a widget worth locating (the lab's widget map).
  void SetItemCallback(std::function<void(const char*)> f) { on_item_ = std::move(f); }

 private:
  void Post(LinkCommandType type);
  void DrawMessages();                    // the last command's outcome, the Execute's limits note
  void DrawReal(const SceneInfo& scene);  // the simulated real arm against the measured one

  std::function<void(const char*)> on_item_;
  LinkChannel* channel_ = nullptr;
  LinkView view_;
  char device_[256] = "emu";
  char tables_[512] = "";
  float rate_ = 50.f;
  int mode_ = 0;  // Monitor, Mirror, Execute
  std::vector<std::string> log_;
  SignalHistory history_{12, size_t{1} << 14};  // q_desired[6], q_measured[6] at the link rate
  // A real-arm execute: q_sim[7], q_meas[7], p_sim[3], p_meas[3] (mm) at the link rate.
  SignalHistory real_{20, size_t{1} << 14};
  ScopeConfig scope_, real_scope_, tip_scope_;
  int joint_ = 0, real_joint_ = 0;
};

}  // namespace armlab::ui
