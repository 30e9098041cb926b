// The Controller tab's Frequency section: a measured frequency response of the closed loop with
// the live controller and gains, run by the app's worker (app/loops/freq_worker.h) on a copy of
// the scenario, never the live session; the Bode overlay of the last results in a window over
// the 3D view; and the Lessons menu's bandwidth lesson (observer on against off) on the same
// worker.
#include "ui/panel_frequency.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "ui/panels.h"

namespace armlab::ui {

namespace {

namespace fs = std::filesystem;

// The curves' colours, oldest first (tests/ui/gui_window_frequency_test.cpp counts their pixels),
// on the scopes' background.
constexpr int kPalette[FreqView::kMaxCurves][3] = {
    {80, 140, 245}, {245, 150, 60}, {90, 200, 90}, {225, 90, 210}};
constexpr int kPlotBg[3] = {20, 22, 27};
constexpr double kCoherent = 0.9;  // segments below it are drawn thin and pale

ImU32 Rgb(const int* c, float alpha = 1.f) {
  return ImGui::ColorConvertFloat4ToU32(ImVec4(c[0] / 255.f, c[1] / 255.f, c[2] / 255.f, alpha));
}

double Db(double gain) { return 20.0 * std::log10(std::max(gain, 1e-300)); }

std::string Hz(double f) {
  char buf[32];
  if (!std::isfinite(f)) return "none";
  std::snprintf(buf, sizeof buf, "%.3g Hz", f);
  return buf;
}

}  // namespace

void FrequencyPanel::DrawSection(const SceneInfo& scene, int controller_index,
                                 const std::vector<ParamView>& params, int dof) {
  const bool open = ImGui::CollapsingHeader("Frequency");
  on_item_("freq_header");
  if (!open) return;
  if (!channel_) {
    ImGui::TextDisabled("no frequency-response worker in this build");
    return;
  }
  const FreqView& v = view_;  // copied at the start of the frame (Update)
  const float fs = ImGui::GetFontSize();
  ImGui::PushID("freq");
  ImGui::BeginDisabled(v.running);
  static const char* const kInputs[] = {"joint torque", "tip force x", "tip force y",
                                        "tip force z"};
  ImGui::SetNextItemWidth(8.f * fs);
  ImGui::Combo("input", &input_, kInputs, 4);
  on_item_("freq_input");
  if (input_ == 0) {
    SameLineIfFits(LabelledWidth("joint", 5.f * fs));
    ImGui::SetNextItemWidth(5.f * fs);
    if (ImGui::InputInt("joint", &joint_, 1, 1)) joint_ = std::clamp(joint_, 1, dof);
    on_item_("freq_joint");
  }
  ImGui::SetNextItemWidth(4.5f * fs);
  if (ImGui::InputDouble("to", &lo_Hz_, 0.0, 0.0, "%.3g")) lo_Hz_ = std::clamp(lo_Hz_, 0.01, 400.0);
  on_item_("freq_lo");
  SameLineIfFits(LabelledWidth("Hz", 4.5f * fs));
  ImGui::SetNextItemWidth(4.5f * fs);
  if (ImGui::InputDouble("Hz", &hi_Hz_, 0.0, 0.0, "%.3g")) hi_Hz_ = std::clamp(hi_Hz_, 0.02, 499.0);
  on_item_("freq_hi");
  SameLineIfFits(LabelledWidth("held pose", ImGui::GetFrameHeight()));
  ImGui::Checkbox("held pose", &hold_);
  on_item_("freq_hold");
  ImGui::EndDisabled();
  HelpMarker(
      "Injects a small multisine (Schroeder phases, one window = 1 / the low frequency) as a "
      "torque at the joint (or a tip force along an axis) and measures the disturbance-to-error "
      "response |S| by H1 with coherence, with the live controller and every live gain, in the "
      "background on a copy of the scenario: the live simulation goes on untouched. Held pose: "
      "q_d(0) held still; else the scenario's reference. Lines with coherence < 0.9 are pale: "
      "the scenario's own disturbances (tau_d, the force step, noise) do not repeat with the "
      "window and lower it; the bandwidth lesson (Lessons menu) turns them off.");
  ImGui::BeginDisabled(v.running || scene.scenario_path.empty() || controller_index < 0 ||
                       controller_index >= static_cast<int>(scene.controller_names.size()));
  if (ImGui::Button("Measure")) {
    FreqCommand c;
    c.scenario = scene.scenario_path;
    c.controller = scene.controller_names[static_cast<size_t>(controller_index)];
    for (const auto& p : params) c.gains.emplace_back(p.name, p.value);
    c.input = input_ == 0 ? FreqInput::kJointTorque : FreqInput::kEeForce;
    c.joint = joint_;
    c.axis = std::max(0, input_ - 1);
    c.f_lo_Hz = lo_Hz_;
    c.f_hi_Hz = hi_Hz_;
    c.hold = hold_;
    channel_->Post(c);
    show_plot_ = true;
  }
  ImGui::EndDisabled();
  on_item_("freq_start");
  ImGui::SameLine();
  ImGui::BeginDisabled(!v.running);
  if (ImGui::Button("Cancel")) {
    FreqCommand c;
    c.type = FreqCommandType::kCancel;
    channel_->Post(c);
  }
  ImGui::EndDisabled();
  on_item_("freq_cancel");
  SameLineIfFits(ImGui::CalcTextSize("Clear").x + 2 * ImGui::GetStyle().FramePadding.x);
  ImGui::BeginDisabled(v.running || v.curves.empty());
  if (ImGui::Button("Clear")) {
    FreqCommand c;
    c.type = FreqCommandType::kClear;
    channel_->Post(c);
  }
  ImGui::EndDisabled();
  on_item_("freq_clear");
  SameLineIfFits(LabelledWidth("plot", ImGui::GetFrameHeight()));
  ImGui::Checkbox("plot", &show_plot_);
  on_item_("freq_show_plot");
  if (v.run > 0) {
    char text[96];
    std::snprintf(text, sizeof text, "%.0f %%  %.1f s", 100.0 * v.progress, v.elapsed_s);
    ImGui::ProgressBar(static_cast<float>(v.progress), ImVec2(-1, 0), text);
    on_item_("freq_progress");
    ImGui::TextWrapped("%s", v.message.c_str());
    on_item_("freq_status");
  }
  ImGui::PopID();
}

// The frequency-domain lesson: not an A/B pair of time runs, so not the loop's; it runs on the
// section's worker and leaves the session as it is.
bool FrequencyPanel::DrawLessonItem() {
  if (!channel_ || view_.lesson_title.empty()) return false;
  bool started = false;
  if (ImGui::MenuItem(view_.lesson_title.c_str(), nullptr, false, !view_.running)) {
    StartLesson();
    started = true;
  }
  on_item_("lesson:bandwidth");
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("%s", view_.lesson_caption.c_str());
  return started;
}

void FrequencyPanel::StartLesson() {
  FreqCommand c;
  c.type = FreqCommandType::kLesson;
  c.scenario = (fs::path(scenario_dir_).parent_path() / view_.lesson_scenario).string();
  channel_->Post(c);
  show_plot_ = true;
}

// The Bode overlay: over the 3D view's top right, while there is something to show and the
// user has not closed it. The bandwidth lesson's caption heads it while its curves are the last.
void FrequencyPanel::DrawWindow(const ImVec4& view, bool panels_hidden) {
  plot_shown_ = false;
  if (!channel_) return;
  const FreqView& v = view_;
  if (!show_plot_ || panels_hidden || (v.curves.empty() && !v.running)) return;
  const float fs = ImGui::GetFontSize(), pad = 8.f;
  const float vw = view.z - view.x, vh = view.w - view.y;
  if (vw < 12.f * fs || vh < 8.f * fs) return;  // no room beside the arm
  const ImVec2 size(std::min(40.f * fs, vw - 2 * pad), std::min(26.f * fs, vh - 2 * pad));
  ImGui::SetNextWindowPos(ImVec2(view.z - pad, view.y + pad), ImGuiCond_Always, ImVec2(1.f, 0.f));
  ImGui::SetNextWindowSize(size, ImGuiCond_Always);
  ImGui::SetNextWindowBgAlpha(0.9f);
  const ImGuiWindowFlags flags = ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoCollapse |
                                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                 ImGuiWindowFlags_NoFocusOnAppearing;
  bool keep = true;
  if (ImGui::Begin("Frequency response (|S|)###freq_window", &keep, flags)) {
    plot_shown_ = true;
    const ImVec2 a = ImGui::GetWindowPos(), sz = ImGui::GetWindowSize();
    window_rect_ = ImVec4(a.x, a.y, a.x + sz.x, a.y + sz.y);
    const bool lesson = v.lesson_run > 0 && v.lesson_run == v.run;
    if (lesson) {
      ImGui::TextColored(ImVec4(1, 0.85f, 0.4f, 1), "%s", v.lesson_title.c_str());
      ImGui::TextWrapped("%s", v.lesson_caption.c_str());
      on_item_("freq_lesson_caption");
    }
    if (v.running) {
      ImGui::TextDisabled("%.0f %%: %s", 100.0 * v.progress, v.message.c_str());
    }
    // Below the plot: a legend line per curve (its figures on a line of their own where they
    // do not fit beside the label), the comparison's lines.
    const float line = ImGui::GetTextLineHeightWithSpacing();
    const float avail_w = ImGui::GetContentRegionAvail().x;
    std::vector<std::string> figures;
    float legend_lines = v.compared ? 2.f : 0.f;
    for (const FreqCurve& c : v.curves) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "(%zu lines, %.3g %s RMS, %.2f s CPU%s)", c.f_Hz.size(),
                    c.amplitude, c.joint_input ? "N m" : "N", c.cpu_s,
                    c.status == "finished" ? "" : (", " + c.status).c_str());
      figures.emplace_back(buf);
      const bool beside =
          ImGui::CalcTextSize((c.label + "  " + figures.back()).c_str()).x <= avail_w;
      legend_lines += beside ? 1.f : 1.f + std::ceil(ImGui::CalcTextSize(buf).x / avail_w);
    }
    const float h = ImGui::GetContentRegionAvail().y - line * legend_lines;
    if (h > 4.f * fs && !v.curves.empty()) DrawBode(avail_w, h);
    for (size_t i = 0; i < v.curves.size(); ++i) {
      const FreqCurve& c = v.curves[i];
      ImGui::TextColored(ImGui::ColorConvertU32ToFloat4(Rgb(kPalette[i])), "%s", c.label.c_str());
      if (ImGui::CalcTextSize((c.label + "  " + figures[i]).c_str()).x <= avail_w) {
        ImGui::SameLine();
        ImGui::TextDisabled("%s", figures[i].c_str());
      } else {
        ImGui::PushStyleColor(ImGuiCol_Text, ImGui::GetStyleColorVec4(ImGuiCol_TextDisabled));
        ImGui::TextWrapped("%s", figures[i].c_str());
        ImGui::PopStyleColor();
      }
      on_item_(("freq_curve:" + std::to_string(i)).c_str());
    }
    if (v.compared) {
      const size_t n = v.curves.size();
      std::string text = v.curves[n - 1].label + " / " + v.curves[n - 2].label + ": -3 dB at " +
                         Hz(v.cross_minus3db_Hz) + ", 0 dB crossover at " + Hz(v.cross_0db_Hz);
      if (lesson && std::isfinite(v.lesson_corner_Hz))
        text += " (observer corner c / 2 pi = " + Hz(v.lesson_corner_Hz) + ")";
      ImGui::TextWrapped("%s", text.c_str());
      on_item_("freq_crossover");
    }
  }
  ImGui::End();
  if (!keep) show_plot_ = false;
}

// |S| in dB over log10 f, every curve of the view; segments between two lines with coherence
// >= 0.9 thick and full, the others thin and pale; the comparison's -3 dB and 0 dB frequencies as
// vertical lines.
void FrequencyPanel::DrawBode(float width, float height) {
  const FreqView& v = view_;
  ImDrawList* dl = ImGui::GetWindowDrawList();
  const ImVec2 p0 = ImGui::GetCursorScreenPos();
  ImGui::InvisibleButton("##bode", ImVec2(width, height));
  on_item_("freq_plot");
  const float fs = ImGui::GetFontSize();
  // The frame: room for the dB labels at the left and the frequencies below.
  const ImVec2 r0(p0.x + 3.2f * fs, p0.y + 0.4f * fs),
      r1(p0.x + width - 0.6f * fs, p0.y + height - 1.4f * fs);
  dl->AddRectFilled(p0, ImVec2(p0.x + width, p0.y + height), Rgb(kPlotBg));
  double x_lo = INFINITY, x_hi = -INFINITY, y_lo = INFINITY, y_hi = -INFINITY;
  for (const auto& c : v.curves) {
    for (size_t k = 0; k < c.f_Hz.size(); ++k) {
      if (!(c.f_Hz[k] > 0) || !(c.gain[k] > 0)) continue;
      x_lo = std::min(x_lo, std::log10(c.f_Hz[k]));
      x_hi = std::max(x_hi, std::log10(c.f_Hz[k]));
      y_lo = std::min(y_lo, Db(c.gain[k]));
      y_hi = std::max(y_hi, Db(c.gain[k]));
    }
  }
  if (!(x_hi > x_lo) || !(y_hi >= y_lo) || r1.x <= r0.x || r1.y <= r0.y) return;
  // A dB step whose labels do not touch (a label a line apart at the least).
  double step_db = 10.0;
  while ((y_hi - y_lo) / step_db * 1.3 * fs > r1.y - r0.y && step_db < 1e4) step_db *= 2.0;
  y_lo = std::floor(y_lo / step_db) * step_db;
  y_hi = std::max(std::ceil(y_hi / step_db) * step_db, y_lo + step_db);
  auto X = [&](double lf) {
    return r0.x + static_cast<float>((lf - x_lo) / (x_hi - x_lo)) * (r1.x - r0.x);
  };
  auto Y = [&](double db) {
    return r1.y - static_cast<float>((db - y_lo) / (y_hi - y_lo)) * (r1.y - r0.y);
  };
  const ImU32 grid = IM_COL32(70, 74, 84, 255), text = IM_COL32(170, 174, 184, 255);
  char label[32];
  for (double db = y_lo; db <= y_hi + 1e-9; db += step_db) {
    dl->AddLine(ImVec2(r0.x, Y(db)), ImVec2(r1.x, Y(db)), grid);
    std::snprintf(label, sizeof label, "%.0f", db);
    dl->AddText(ImVec2(p0.x + 0.2f * fs, Y(db) - 0.5f * fs), text, label);
  }
  for (int dec = static_cast<int>(std::floor(x_lo)); dec <= static_cast<int>(std::ceil(x_hi));
       ++dec) {
    const bool narrow = X(1.0) - X(0.0) < 7.f * fs;  // a decade too narrow for 2 and 5
    for (int m : {1, 2, 5}) {
      const double lf = dec + std::log10(static_cast<double>(m));
      if (lf < x_lo - 1e-9 || lf > x_hi + 1e-9) continue;
      dl->AddLine(ImVec2(X(lf), r0.y), ImVec2(X(lf), r1.y), grid);
      if (narrow && m != 1) continue;
      std::snprintf(label, sizeof label, "%g", std::pow(10.0, lf));
      const float w = ImGui::CalcTextSize(label).x;  // centred, kept inside the plot
      dl->AddText(ImVec2(std::min(X(lf) - 0.5f * w, p0.x + width - w - 2.f), r1.y + 0.15f * fs),
                  text, label);
    }
  }
  const char* title = v.curves.back().joint_input ? "|S| in dB re 1 rad/(N m) over f in Hz"
                                                  : "|S| in dB re 1 m/N over f in Hz";
  if (ImGui::CalcTextSize(title).x > r1.x - r0.x - 0.6f * fs) title = "|S| (dB) over f (Hz)";
  dl->AddText(ImVec2(r0.x + 0.3f * fs, r0.y), text, title);
  dl->PushClipRect(r0, r1, true);
  for (size_t i = 0; i < v.curves.size(); ++i) {
    const FreqCurve& c = v.curves[i];
    for (size_t k = 1; k < c.f_Hz.size(); ++k) {
      const bool sure = c.coherence[k - 1] >= kCoherent && c.coherence[k] >= kCoherent;
      dl->AddLine(ImVec2(X(std::log10(c.f_Hz[k - 1])), Y(Db(c.gain[k - 1]))),
                  ImVec2(X(std::log10(c.f_Hz[k])), Y(Db(c.gain[k]))),
                  Rgb(kPalette[i], sure ? 1.f : 0.55f), sure ? 3.f : 1.5f);
    }
  }
  if (v.compared) {
    for (double f : {v.cross_minus3db_Hz, v.cross_0db_Hz}) {
      if (!(f > 0)) continue;
      for (float y = r0.y; y < r1.y; y += 8.f)
        dl->AddLine(ImVec2(X(std::log10(f)), y), ImVec2(X(std::log10(f)), std::min(y + 4.f, r1.y)),
                    IM_COL32(230, 230, 230, 255));
    }
    if (v.cross_minus3db_Hz > 0) {
      const std::string t = "-3 dB: " + Hz(v.cross_minus3db_Hz);
      dl->AddText(ImVec2(X(std::log10(v.cross_minus3db_Hz)) + 0.3f * fs, r0.y + 1.2f * fs),
                  IM_COL32(230, 230, 230, 255), t.c_str());
    }
  }
  dl->PopClipRect();
}

}  // namespace armlab::ui
