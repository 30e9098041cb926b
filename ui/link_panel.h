// The robot-link panel: connects to the real arm's controller board (or its in-process
// emulator) through engine/link/link_session.h; Mirror / Execute / Monitor; measured vs desired
// joints in a scope; a ghost arm of the measured joints. Built without the link library it
// says so and offers nothing.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "ui/scope.h"
#include "ui/snapshot.h"

namespace armlab::ui {

class LinkPanel {
 public:
  LinkPanel();
  ~LinkPanel();
  // Draws the panel's contents (inside a collapsing header of the controls window).
  void Draw(const Snapshot& snap, const SceneInfo& scene);
  // Called every frame: feeds Mirror with the simulated arm's joints, drains samples.
  void Update(const Snapshot& snap);
  // Measured joints for the ghost arm; false when none (not connected or not in Monitor).
  bool Ghost(Eigen::VectorXd* q) const;
  bool available() const;
  // "disconnected", "connected", "enabled", "alarm", "hung-up" (link::ToString), or "none".
  std::string state() const;
  // Called with a name after drawing a widget worth locating (the lab's widget map).
  void SetItemCallback(std::function<void(const char*)> f) { on_item_ = std::move(f); }

 private:
  std::function<void(const char*)> on_item_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace armlab::ui
