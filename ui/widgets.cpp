// Small ImGui helpers shared by the panels.
#include <cstdio>
#include <ctime>

#include "ui/panels.h"

namespace armlab::ui {

void HelpMarker(const std::string& text) {
  if (text.empty()) return;
  // Beside the item when it fits, else on the next line: never cut off at the panel's edge
  // (a large UI scale in a narrow panel).
  SameLineIfFits(ImGui::CalcTextSize("(?)").x);
  ImGui::TextDisabled("(?)");
  if (ImGui::IsItemHovered()) {
    ImGui::BeginTooltip();
    ImGui::PushTextWrapPos(ImGui::GetFontSize() * 30.f);
    ImGui::TextUnformatted(text.c_str());
    ImGui::PopTextWrapPos();
    ImGui::EndTooltip();
  }
}

bool SliderD(const char* label, double* v, double lo, double hi, const char* fmt, bool log_scale) {
  return ImGui::SliderScalar(
      label, ImGuiDataType_Double, v, &lo, &hi, fmt,
      ImGuiSliderFlags_AlwaysClamp | (log_scale ? ImGuiSliderFlags_Logarithmic : 0));
}

void SameLineIfFits(float w) {
  const float right = ImGui::GetWindowPos().x + ImGui::GetWindowContentRegionMax().x;
  if (ImGui::GetItemRectMax().x + ImGui::GetStyle().ItemSpacing.x + w <= right) ImGui::SameLine();
}

float LabelledWidth(const char* label, float frame_w) {
  const float text = ImGui::CalcTextSize(label, nullptr, true).x;
  return text > 0 ? frame_w + ImGui::GetStyle().ItemInnerSpacing.x + text : frame_w;
}

std::string Timestamp() {
  char buf[32];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  localtime_r(&t, &tm);
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

bool InputString(const char* label, std::string* s) {
  char buf[1024];
  std::snprintf(buf, sizeof buf, "%s", s->c_str());
  if (ImGui::InputText(label, buf, sizeof buf)) {
    *s = buf;
    return true;
  }
  return false;
}

}  // namespace armlab::ui
