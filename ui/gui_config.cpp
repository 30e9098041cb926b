// gui.json beside imgui.ini: plots, view, pacing, gains per controller.
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/gui_settings.h"
#include "ui/lab_ui.h"
#include "ui/panel_plots.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

void LabUi::LoadConfig() {
  config_messages_.clear();
  const std::string path = config_dir_ + "/gui.json";
  // The folder must take the file at exit: said now, not found out at the end of a session.
  {
    std::error_code ec;
    fs::create_directories(config_dir_, ec);
    const std::string probe = config_dir_ + "/.gui.json.probe";
    std::FILE* f = std::fopen(probe.c_str(), "w");
    config_writable_ = f != nullptr;
    if (f) std::fclose(f);
    fs::remove(probe, ec);
    if (!config_writable_) {
      config_messages_.push_back("settings folder " + config_dir_ + " is not writable (" +
                                 std::strerror(errno) + "): settings will not be saved");
    }
  }
  bool problem = false;
  const GuiSettings g = ReadGuiSettings(path, &config_messages_, &problem);
  if (problem) {
    // Kept for the user to look at; gui.json is written afresh at exit.
    const std::string bad = path + ".bad";
    std::error_code ec;
    fs::remove(bad, ec);
    fs::rename(path, bad, ec);
    config_messages_.push_back(ec ? "could not keep the broken file as " + bad + ": " +
                                        ec.message() + " (it is not overwritten at exit)"
                                  : "the broken file is kept as " + bad);
    if (ec) keep_broken_config_ = true;
  }
  plots_->Load(g);
  if (g.vsync) vsync_ = *g.vsync;
  if (g.fps_cap) fps_cap_ = *g.fps_cap;
  if (g.rtf) settings_.rtf = *g.rtf;
  if (g.loop) settings_.loop_trajectory = *g.loop;
  if (g.restore_gains) restore_gains_ = *g.restore_gains;
  view3d_->Load(g);  // what the 3D view shows, its camera
  if (g.welcome_seen) welcome_seen_ = *g.welcome_seen;
  if (g.last_scenario) last_scenario_ = *g.last_scenario;
  if (g.ui_scale) ui_scale_ = static_cast<float>(*g.ui_scale);
  if (g.plots_share) plots_share_ = static_cast<float>(*g.plots_share);
  if (g.controls_width) left_w_ = static_cast<float>(*g.controls_width);
  if (g.window) {
    win_x_ = (*g.window)[0];
    win_y_ = (*g.window)[1];
    win_w_ = (*g.window)[2];
    win_h_ = (*g.window)[3];
    win_pos_known_ = true;
  }
  saved_gains_ = g.gains;
  Changed();
}

void LabUi::AddNotice(const std::string& text) {
  config_messages_.push_back(text);
  notices_dismissed_ = false;
}

bool LabUi::SaveConfig(std::string* error) const {
  if (config_dir_.empty()) return true;
  nlohmann::json j;
  plots_->Save(&j);
  j["vsync"] = vsync_;
  j["fps_cap"] = fps_cap_;
  j["rtf"] = settings_.rtf;
  j["loop"] = settings_.loop_trajectory;
  j["restore_gains"] = restore_gains_;
  view3d_->Save(&j);  // show_*, camera
  j["last_scenario"] = last_scenario_;
  j["ui_scale"] = ui_scale_;
  j["plots_share"] = plots_share_;
  j["controls_width"] = left_w_;
  j["welcome_seen"] = true;  // the first start's pointer to Lessons and Help is shown once
  if (win_w_ > 0 && win_h_ > 0) j["window"] = {win_x_, win_y_, win_w_, win_h_};
  auto gains = saved_gains_;
  const auto& names = scene_info_.controller_names;
  if (controller_ >= 0 && controller_ < static_cast<int>(names.size())) {
    auto& g = gains[names[static_cast<size_t>(controller_)]];
    for (const auto& p : params_) g[p.name] = p.value;
  }
  j["gains"] = gains;
  const std::string path = config_dir_ + "/gui.json";
  if (keep_broken_config_) {
    if (error) *error = path + " is broken and could not be kept aside: not overwritten";
    return false;
  }
  // A temporary file renamed over gui.json: a full disk or a killed process never leaves half a
  // file. Bad UTF-8 (a scenario path) is replaced, not thrown.
  std::error_code ec;
  fs::create_directories(config_dir_, ec);
  const std::string tmp = path + ".tmp";
  const std::string text = j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) {
    if (error) *error = "cannot save the settings to " + path + ": " + std::strerror(errno);
    return false;
  }
  const bool wrote = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  const int saved_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !closed) {
    if (error)
      *error =
          "cannot save the settings to " + tmp + ": " + std::strerror(wrote ? errno : saved_errno);
    fs::remove(tmp, ec);
    return false;
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    if (error) *error = "cannot save the settings to " + path + ": " + ec.message();
    fs::remove(tmp, ec);
    return false;
  }
  return true;
}

}  // namespace armlab::ui
