// The Controller tab: controller chooser, then its gains (ui/panel_gains.h) with the Tune and
// Frequency sections between the gain sets and the gain table.
#include <map>
#include <string>

#include "ui/lab_ui.h"
#include "ui/panel_gains.h"
#include "ui/panels.h"

namespace armlab::ui {

void LabUi::DrawController(const Snapshot& snap) {
  const auto& names = scene_info_.controller_names;
  const char* cur = snap.controller >= 0 && snap.controller < static_cast<int>(names.size())
                        ? names[static_cast<size_t>(snap.controller)].c_str()
                        : "-";
  static const std::map<std::string, std::string> kPretty = {
      {"rbf_ndo", "RBF + NDO (paper)"}, {"smc_ndo", "SMC + NDO"}, {"smc_sign", "SMC (sign)"},
      {"pd_ndo", "PD + NDO"},           {"fa_smc", "FA-SMC"},     {"ctc", "computed torque"}};
  auto pretty = [&](const std::string& n) {
    auto it = kPretty.find(n);
    return it == kPretty.end() ? n : it->second + "  [" + n + "]";
  };
  if (ImGui::BeginCombo("controller", pretty(cur).c_str())) {
    for (size_t i = 0; i < names.size(); ++i) {
      if (ImGui::Selectable(pretty(names[i]).c_str(), static_cast<int>(i) == snap.controller)) {
        Post(CommandType::kSwitchController, static_cast<int>(i));
      }
    }
    ImGui::EndCombo();
  }
  Remember("controller");
  HelpMarker(
      "Switching while running keeps time, plant state, reference, metrics, log and "
      "disturbances. The new controller starts fresh (RBF weights, observer state) from "
      "the measured state, with its default gains plus the scenario's overrides.");
  gains_->DrawGainSets(snap);
  tune_->Draw(scene_info_, gains_->controller(), gains_->params());
  freq_->DrawSection(scene_info_, gains_->controller(), gains_->params(),
                     model() ? model()->dof() : 6);
  gains_->DrawTable(cur);
}

}  // namespace armlab::ui
