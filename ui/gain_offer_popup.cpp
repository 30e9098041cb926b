// The gain offer's popup (ui/gain_offer_popup.h): apply now (ramped) or at the next reset.
#include "ui/gain_offer_popup.h"

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "ui/panels.h"

namespace armlab::ui {

// Gains by name: at once, ramped over ramp_s, or held for the next reset; the note says which.
std::string GainOfferPopup::Post(const Gains& gains, bool at_reset, double ramp_s,
                                 bool reset_weights, const std::string& what) {
  for (const auto& [name, value] : gains) set_gain_(name, value, at_reset ? 0.0 : ramp_s, at_reset);
  if (reset_weights && !at_reset) reset_weights_();
  char how[96] = "";
  if (at_reset) {
    std::snprintf(how, sizeof how, ", held for the next reset%s",
                  reset_weights ? " (which resets the weights)" : "");
  } else if (ramp_s > 0) {
    std::snprintf(how, sizeof how, ", ramped over %.2g s%s", ramp_s,
                  reset_weights ? ", weights reset" : "");
  } else if (reset_weights) {
    std::snprintf(how, sizeof how, ", weights reset");
  }
  return what + how;
}

void GainOfferPopup::Offer(std::string what, Gains gains, const std::string& file,
                           const std::string& controller) {
  offer_.open = true;
  offer_.what = std::move(what);
  offer_.gains = std::move(gains);
  offer_.file = file;
  offer_.controller = controller;
  // After a runaway the weights are what is wrong: the gains alone, even back at sane values,
  // leave f_hat far off for the rest of the run (issue 21: a 26 mm spike and > 1 mm after).
  // Otherwise the box stays as the user left it.
  offer_.reset_weights = offer_.reset_weights || runaway_;
}

bool GainOfferPopup::IsJump(double from, double to) {
  if (from == 0.0 || !std::isfinite(from) || !std::isfinite(to)) return false;
  const double k = to / from;
  return k > 2.0 || k < 0.5;
}

// The choice of an offered gain change: a small modal popup in the middle of the window (it
// covers, never moves, the panel's widgets).
bool GainOfferPopup::Draw(Applied* applied) {
  if (offer_.open && !ImGui::IsPopupOpen("apply gains")) ImGui::OpenPopup("apply gains");
  if (!ImGui::BeginPopupModal("apply gains", nullptr, ImGuiWindowFlags_AlwaysAutoResize))
    return false;
  ImGui::TextUnformatted(offer_.what.c_str());
  on_item_("gains_offer");
  if (runaway_) {
    ImGui::TextColored(ImVec4(1, 0.6f, 0.4f, 1),
                       "The divergence watch warned: the networks' weights ran away.");
  }
  char now[48];
  std::snprintf(now, sizeof now, "apply now (ramp %.2g s)", ramp_s_);
  int pick = 0;
  if (ImGui::Button(now)) pick = 1;
  on_item_("gains_apply_now");
  ImGui::SameLine();
  if (ImGui::Button("at the next reset")) pick = 2;
  on_item_("gains_apply_at_reset");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "The run keeps its gains; Reset (Backspace), the loop's next pass or Reset weights "
        "applies them, as if set at t = 0.");
  ImGui::Checkbox("reset the weights", &offer_.reset_weights);
  on_item_("gains_reset_weights");
  ImGui::SameLine();
  if (ImGui::Button("cancel")) pick = 3;
  on_item_("gains_cancel");
  bool posted = false;
  if (pick != 0) {
    if (pick != 3) {
      *applied = {Post(offer_.gains, pick == 2, ramp_s_, offer_.reset_weights, offer_.what),
                  offer_.file, offer_.controller};
      posted = true;
    }
    offer_.open = false;
    offer_.gains.clear();
    ImGui::CloseCurrentPopup();
  }
  ImGui::EndPopup();
  return posted;
}

void GainOfferPopup::DrawRamp() {
  ImGui::SetNextItemWidth(5.f * ImGui::GetFontSize());
  if (SliderD("##gain_ramp", &ramp_s_, 0.0, 2.0, "ramp %.2f s", false))
    ramp_s_ = std::max(0.0, ramp_s_);
  on_item_("gain_ramp");
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "A gain set (Load gains, Tune > Apply, a gain-set file) or a slider jump past 2x while "
        "the run is under way asks: apply now moves each gain linearly from its value to the "
        "new one over this much simulated time (0: at once; a step of several gains mid-run is "
        "a jolt the observer and the networks answer with a transient), or at the next reset.");
}

bool GainOfferPopup::HoldJump(const std::string& name, double before, double value, bool changed,
                              bool running) {
  if (ImGui::IsItemActivated()) jump_from_ = before;
  if (changed && running && (jump_held_ == name || IsJump(jump_from_, value))) {
    jump_held_ = name;
    changed = false;
  }
  if (jump_held_ == name && ImGui::IsItemDeactivated()) {
    jump_held_.clear();
    if (IsJump(jump_from_, value)) {
      char what[128];
      std::snprintf(what, sizeof what, "%s %.4g -> %.4g (x %.3g)", name.c_str(), jump_from_, value,
                    value / jump_from_);
      Offer(what, {{name, value}}, "", "");
    } else {
      changed = true;  // back within 2x before the release: as any small move
    }
  }
  return changed;
}

}  // namespace armlab::ui
