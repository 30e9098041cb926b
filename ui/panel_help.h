// The keys and mouse window (F1, ?, View > Keys and mouse): whether it is open, and the rows it
// drew this frame (for the widget map's help_rows).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace armlab::ui {

class HelpWindow {
 public:
  // config_dir: shown at the bottom (where gui.json is). on_item: after a widget worth locating;
  // on_panel: the window's rectangle (the lab's widget and panel maps).
  HelpWindow(std::string config_dir, std::function<void(const char*)> on_item,
             std::function<void(const char*)> on_panel)
      : config_dir_(std::move(config_dir)),
        on_item_(std::move(on_item)),
        on_panel_(std::move(on_panel)) {}
  void Toggle() { shown_ = !shown_; }
  bool* shown() { return &shown_; }  // the View menu's item
  // Each frame: forgets the rows drawn, then draws the window when it is open (below a menu bar
  // `top` pixels high).
  void Draw(float top);
  const std::vector<std::string>& rows() const { return rows_; }

 private:
  std::string config_dir_;
  std::function<void(const char*)> on_item_, on_panel_;
  bool shown_ = false;
  std::vector<std::string> rows_;
};

}  // namespace armlab::ui
