// gui.json, the window's settings file, read as data from outside (issue 25 item 1): every field
// is checked on its own (type, finite, range, min < max with a bounded span, sizes, lengths); a
// field that fails is left out (the window keeps its default) and named in a message. Nothing
// here throws or crashes on any input (tests/fuzz/fuzz_gui_settings.cpp). No ImGui: LabUi
// (ui/gui_config.cpp) applies what is present.
#pragma once

#include <array>
#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace armlab::ui {

// The bounds a field is checked against (LabUi clamps its widgets to the same).
struct GuiSettingsLimits {
  static constexpr double kMinWindowS = 0.005, kMaxWindowS = 60.0;
  static constexpr int kMaxColumns = 6, kMaxScopeJoint = 15;
  static constexpr size_t kMaxScopes = 32, kMaxSeries = 64, kMaxGainSets = 64, kMaxGains = 256;
  static constexpr double kMaxRange = 1e9;  // |min|, |max| of a fixed scope range
  static constexpr int kMinFpsCap = 30, kMaxFpsCap = 240;
  static constexpr double kMinRtf = 0.1, kMaxRtf = 20.0;
  static constexpr double kMinUiScale = 0.75, kMaxUiScale = 2.5;
  static constexpr double kMinPlotsShare = 0.15, kMaxPlotsShare = 0.8;
  static constexpr double kMaxControlsWidth = 16384.0;
  static constexpr int kMaxWindowPos = 65536, kMinWindowW = 1, kMinWindowH = 1,
                       kMaxWindowSize = 16384;
  static constexpr double kMinCameraDistance = 0.05, kMaxCameraDistance = 20.0;
  static constexpr double kMaxElevation = 1.55, kMaxAzimuth = 1e4;
  static constexpr size_t kMaxPath = 4096, kMaxName = 128;
  static constexpr size_t kMaxFileBytes = size_t{1} << 20;  // 1 MiB: gui.json is a few KB
};

struct GuiScopeSettings {
  std::optional<bool> autoscale;
  std::optional<float> min, max;  // both or neither (a valid range)
  std::vector<std::optional<bool>> visible;
};

// What gui.json holds; a field is set only when it was present and valid.
struct GuiSettings {
  std::optional<double> plot_window_s;
  std::optional<int> plot_columns, scope_joint;
  std::vector<GuiScopeSettings> scopes;
  std::optional<bool> vsync, loop, restore_gains, show_path, show_trace, show_body_frames,
      show_grid, welcome_seen;
  std::optional<int> fps_cap;
  std::optional<double> rtf;
  std::optional<std::string> last_scenario;
  std::optional<double> ui_scale, plots_share, controls_width;
  std::optional<std::array<int, 4>> window;  // x, y, w, h
  std::map<std::string, std::map<std::string, double>> gains;
  std::optional<double> camera_azimuth, camera_elevation, camera_distance;
};

// Parses the text of gui.json; each message names the field and says what was wrong and that
// the default is used. Never throws.
GuiSettings ParseGuiSettings(const std::string& text, std::vector<std::string>* messages);

// Reads `path`: absent -> nothing, no message (a first start); a FIFO, device, directory or a
// file over kMaxFileBytes is refused without reading it; then ParseGuiSettings. `*problem` is
// set when the file exists but could not be used as a whole or in part (so it is kept aside).
GuiSettings ReadGuiSettings(const std::string& path, std::vector<std::string>* messages,
                            bool* problem);

}  // namespace armlab::ui
