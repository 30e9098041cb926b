// The metrics table under the tabs (Eq. 54 and friends).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "ui/lab_ui.h"
#include "ui/panels.h"

namespace armlab::ui {

namespace fs = std::filesystem;

void LabUi::DrawMetrics(const Snapshot& snap) {
  const Metrics& m = snap.metrics;
  if (ImGui::BeginTable("metrics", 4,
                        ImGuiTableFlags_BordersInnerH | ImGuiTableFlags_SizingStretchSame)) {
    ImGui::TableSetupColumn("");
    ImGui::TableSetupColumn("x");
    ImGui::TableSetupColumn("y");
    ImGui::TableSetupColumn("z");
    ImGui::TableHeadersRow();
    auto row = [](const char* name, const std::array<double, 3>& v, double k, const char* fmt) {
      ImGui::TableNextRow();
      ImGui::TableNextColumn();
      ImGui::TextUnformatted(name);
      for (int a = 0; a < 3; ++a) {
        ImGui::TableNextColumn();
        ImGui::Text(fmt, v[static_cast<size_t>(a)] * k);
      }
    };
    row("RMS mm", m.rms, 1e3, "%.4f");
    row("max mm", m.max, 1e3, "%.4f");
    row("MSE m^2", m.mse, 1.0, "%.3e");
    ImGui::EndTable();
  }
  HelpMarker("MSE is Eq. 54: sum(e^2)/n per Cartesian axis (m^2); RMS is its square root.");
  char buf[24 + 10 * kMaxJoints] = "joint RMS mrad:";
  for (int j = 0; j < m.joint_rms.size(); ++j) {
    const size_t len = std::strlen(buf);
    std::snprintf(buf + len, sizeof buf - len, " %.2f", m.joint_rms[j] * 1e3);
  }
  ImGui::TextUnformatted(buf);
  ImGui::Text("peak torque %.2f N m   chattering %.4f N m", m.peak_torque, m.chattering);
  HelpMarker("Chattering index: mean over ticks of (1/n) sum_j |tau_j(k) - tau_j(k-1)|.");
  ImGui::TextDisabled("%lld ticks", static_cast<long long>(m.samples));
  // The last disturbance event (two lines, reserved in the layout: lab_ui.cpp metrics_h).
  const EventView& e = snap.last_event;
  if (!e.valid) {
    ImGui::TextDisabled("no disturbance event yet");
    return;
  }
  char settle[40] = "not settled";
  if (std::isfinite(e.settling_s))
    std::snprintf(settle, sizeof settle, "settled %.0f ms", e.settling_s * 1e3);
  ImGui::Text("event %s @%.3f s, %s%s", e.kind.data(), e.t, settle, e.open ? " (open)" : "");
  ImGui::Text("  peak %.4f mm @%.0f ms  IAE %.2g", e.peak_m * 1e3, e.time_to_peak_s * 1e3,
              e.iae_m_s);
  char more[160];
  std::snprintf(more, sizeof more,
                "ITAE %.3g m s^2, peak torque %.3g N m, torque RMS %.3g N m in the window. ",
                e.itae_m_s2, e.peak_torque_Nm, e.torque_rms_Nm);
  HelpMarker(std::string(more) + "The last disturbance event (force step, impulse, held force, " +
             "perturbation; " + std::to_string(e.count) +
             " since the reset): deviation |e_p - e_p before the event|; settled = stays within "
             "max(2 % of the peak, 0.1 mm) (the scenario's events block) until its 1 s window "
             "ends; IAE (m s) over the recovery. The Cartesian error scope marks its peak and "
             "settling time.");
}

}  // namespace armlab::ui
