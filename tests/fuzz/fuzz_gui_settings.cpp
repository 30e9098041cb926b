// The window's settings parser (ui/gui_settings.h): any text gives settings and messages,
// never an exception or a crash, and every field it returns is inside the bounds it promises
// (the window applies them without further checks).
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "ui/gui_settings.h"

namespace {

using L = armlab::ui::GuiSettingsLimits;

void Check(bool ok) {
  if (!ok) std::abort();
}

template <typename T>
void In(const std::optional<T>& v, double lo, double hi) {
  if (v) Check(std::isfinite(static_cast<double>(*v)) && *v >= lo && *v <= hi);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> messages;
  const armlab::ui::GuiSettings s = armlab::ui::ParseGuiSettings(text, &messages);
  In(s.plot_window_s, L::kMinWindowS, L::kMaxWindowS);
  In(s.plot_columns, 1, L::kMaxColumns);
  In(s.scope_joint, 0, L::kMaxScopeJoint);
  In(s.fps_cap, L::kMinFpsCap, L::kMaxFpsCap);
  In(s.rtf, L::kMinRtf, L::kMaxRtf);
  In(s.ui_scale, L::kMinUiScale, L::kMaxUiScale);
  In(s.plots_share, L::kMinPlotsShare, L::kMaxPlotsShare);
  In(s.controls_width, 0.0, L::kMaxControlsWidth);
  In(s.camera_distance, L::kMinCameraDistance, L::kMaxCameraDistance);
  In(s.camera_elevation, -L::kMaxElevation, L::kMaxElevation);
  In(s.camera_azimuth, -L::kMaxAzimuth, L::kMaxAzimuth);
  Check(s.scopes.size() <= L::kMaxScopes);
  for (const auto& sc : s.scopes) {
    Check(sc.min.has_value() == sc.max.has_value());
    if (sc.min) Check(std::isfinite(*sc.min) && std::isfinite(*sc.max) && *sc.max > *sc.min);
    Check(sc.visible.size() <= L::kMaxSeries);
  }
  if (s.window) {
    Check((*s.window)[2] >= L::kMinWindowW && (*s.window)[2] <= L::kMaxWindowSize);
    Check((*s.window)[3] >= L::kMinWindowH && (*s.window)[3] <= L::kMaxWindowSize);
  }
  if (s.last_scenario) Check(s.last_scenario->size() <= L::kMaxPath);
  Check(s.gains.size() <= L::kMaxGainSets);
  for (const auto& [c, g] : s.gains) {
    Check(g.size() <= L::kMaxGains);
    for (const auto& [n, v] : g) Check(std::isfinite(v));
  }
  // Something was wrong with a text that yields nothing: it was said (an empty object aside).
  for (const auto& m : messages) Check(!m.empty());
  return 0;
}
