// gui.json beside imgui.ini: plots, view, pacing, gains per controller.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

void LabUi::LoadConfig() {
  std::ifstream f(config_dir_ + "/gui.json");
  if (!f) return;
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    window_s_ = std::clamp(j.value("plot_window_s", window_s_), 1.0, 60.0);
    plot_columns_ = std::clamp(j.value("plot_columns", plot_columns_), 1, 6);
    scope_joint_ = std::clamp(j.value("scope_joint", scope_joint_), 0, kMaxJoints - 1);
    SetNdoRbfSeries(channels_, scopes_, scope_joint_);
    if (j.contains("scopes")) {
      for (size_t i = 0; i < scopes_.size() && i < j["scopes"].size(); ++i) {
        const auto& s = j["scopes"][i];
        scopes_[i].autoscale = s.value("autoscale", true);
        scopes_[i].fixed_min = s.value("min", -1.f);
        scopes_[i].fixed_max = s.value("max", 1.f);
        if (s.contains("visible")) {
          for (size_t k = 0; k < scopes_[i].series.size() && k < s["visible"].size(); ++k) {
            scopes_[i].series[k].visible = s["visible"][k].get<bool>();
          }
        }
      }
    }
    vsync_ = j.value("vsync", vsync_);
    fps_cap_ = std::clamp(j.value("fps_cap", fps_cap_), 30, 240);
    settings_.rtf = std::clamp(j.value("rtf", settings_.rtf), 0.1, 1.0);
    settings_.loop_trajectory = j.value("loop", settings_.loop_trajectory);
    restore_gains_ = j.value("restore_gains", restore_gains_);
    show_path_ = j.value("show_path", show_path_);
    show_trace_ = j.value("show_trace", show_trace_);
    show_frames_ = j.value("show_body_frames", show_frames_);
    scene_.show_grid = j.value("show_grid", scene_.show_grid);
    last_scenario_ = j.value("last_scenario", std::string());
    ui_scale_ = std::clamp(j.value("ui_scale", ui_scale_), kMinUiScale, kMaxUiScale);
    plots_share_ = std::clamp(j.value("plots_share", plots_share_), 0.15f, 0.8f);
    left_w_ = std::max(0.f, j.value("controls_width", left_w_));
    if (j.contains("window") && j["window"].is_array() && j["window"].size() == 4) {
      const auto& w = j["window"];
      win_x_ = w[0].get<int>();
      win_y_ = w[1].get<int>();
      win_w_ = std::clamp(w[2].get<int>(), 0, 16384);
      win_h_ = std::clamp(w[3].get<int>(), 0, 16384);
      win_pos_known_ = true;
    }
    if (j.contains("gains")) saved_gains_ = j["gains"].get<decltype(saved_gains_)>();
    if (j.contains("camera")) {
      const auto& c = j["camera"];
      camera_.azimuth = c.value("azimuth", camera_.azimuth);
      camera_.elevation = c.value("elevation", camera_.elevation);
      camera_.distance = c.value("distance", camera_.distance);
    }
    Changed();
  } catch (const std::exception&) {
    // A broken gui.json is ignored (and rewritten at exit).
  }
}

void LabUi::SaveConfig() const {
  if (config_dir_.empty()) return;
  nlohmann::json j;
  j["plot_window_s"] = window_s_;
  j["plot_columns"] = plot_columns_;
  j["scope_joint"] = scope_joint_;
  for (const auto& s : scopes_) {
    nlohmann::json o;
    o["autoscale"] = s.autoscale;
    o["min"] = s.fixed_min;
    o["max"] = s.fixed_max;
    for (const auto& se : s.series) o["visible"].push_back(se.visible);
    j["scopes"].push_back(o);
  }
  j["vsync"] = vsync_;
  j["fps_cap"] = fps_cap_;
  j["rtf"] = settings_.rtf;
  j["loop"] = settings_.loop_trajectory;
  j["restore_gains"] = restore_gains_;
  j["show_path"] = show_path_;
  j["show_trace"] = show_trace_;
  j["show_body_frames"] = show_frames_;
  j["show_grid"] = scene_.show_grid;
  j["last_scenario"] = last_scenario_;
  j["ui_scale"] = ui_scale_;
  j["plots_share"] = plots_share_;
  j["controls_width"] = left_w_;
  if (win_w_ > 0 && win_h_ > 0) j["window"] = {win_x_, win_y_, win_w_, win_h_};
  auto gains = saved_gains_;
  const auto& names = scene_info_.controller_names;
  if (controller_ >= 0 && controller_ < static_cast<int>(names.size())) {
    auto& g = gains[names[static_cast<size_t>(controller_)]];
    for (const auto& p : params_) g[p.name] = p.value;
  }
  j["gains"] = gains;
  j["camera"] = {{"azimuth", camera_.azimuth},
                 {"elevation", camera_.elevation},
                 {"distance", camera_.distance}};
  std::error_code ec;
  fs::create_directories(config_dir_, ec);
  std::ofstream f(config_dir_ + "/gui.json");
  if (f) f << j.dump(2) << "\n";
}

}  // namespace armlab::ui
