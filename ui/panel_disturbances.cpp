// The Disturbances tab (panel_disturbances.h): friction, joint torque, noise, model
// uncertainty, tip force, the mouse perturbation.
#include "ui/panel_disturbances.h"

#include <cstdio>

#include "ui/panels.h"

namespace armlab::ui {

void DisturbancesPanel::Slider(Disturbance d, int* active) {
  const DisturbanceInfo& f = Info(d);
  char fmt[32];
  std::snprintf(fmt, sizeof fmt, *f.unit ? "%s %s" : "%s", f.format, f.unit);
  double& v = shown_[static_cast<size_t>(d)];
  if (SliderD(f.label, &v, f.min, f.max, fmt, f.log_scale)) {
    post_(CommandType::kSetDisturbance, static_cast<int>(d), v);
  }
  if (ImGui::IsItemActive()) *active = static_cast<int>(d);
}

// Every value drawn here is the session's (Snapshot::disturbance); a widget's edit goes out as
// a kSetDisturbance command and comes back in the next snapshot.
void DisturbancesPanel::Draw(const Snapshot& snap) {
  using D = Disturbance;
  for (int i = 0; i < kDisturbances; ++i) {
    if (i != active_) shown_[static_cast<size_t>(i)] = snap.disturbance[static_cast<size_t>(i)];
  }
  if (active_ != kUncertaintyWidget) {
    uncertainty_shown_ = snap.uncertainty_is_pending ? snap.uncertainty_pending : snap.uncertainty;
  }
  int active = -1;
  auto slider = [&](D d) {
    Slider(d, &active);
    if (Info(d).help) HelpMarker(Info(d).help);
  };
  for (D d : {D::kCoulomb, D::kViscous, D::kSineAmplitude, D::kSineFrequency, D::kTorqueNoise,
              D::kQNoise})
    slider(d);
  if (SliderD("model uncertainty", &uncertainty_shown_, -0.5, 2.0, "%+.2f")) {
    post_(CommandType::kSetUncertainty, 0, uncertainty_shown_);
  }
  if (ImGui::IsItemActive()) active = kUncertaintyWidget;
  on_item_("uncertainty");
  HelpMarker(
      "The controller's nominal model is the true one with every mass and inertia scaled "
      "by (1 + this); 0.5 is the paper's M + 0.5 M, below 0 a nominal model lighter than the "
      "arm. Rebuilds the controller (its state resets) once the slider rests.");
  if (snap.uncertainty_is_pending)
    ImGui::TextDisabled("applying %+.2f ...", snap.uncertainty_pending);
  DrawTipForce(snap, &active);
  ImGui::Separator();
  ImGui::TextUnformatted("Mouse perturbation");
  Slider(D::kGrabStiffness, &active);
  on_item_("grab_stiffness");
  HelpMarker(Info(D::kGrabStiffness).help);
  if (snap.link_body >= 0)
    ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.9f, 1), "pulling %.1f N", snap.f_link.norm());
  active_ = active;
}

// The end-effector force: magnitude, direction (or along gravity), a step, held, an impulse.
void DisturbancesPanel::DrawTipForce(const Snapshot& snap, int* active) {
  using D = Disturbance;
  ImGui::Separator();
  ImGui::TextUnformatted("End-effector force");
  Slider(D::kForceMagnitude, active);
  on_item_("force_magnitude");
  bool along = shown_[static_cast<size_t>(D::kForceAlongGravity)] != 0.0;
  if (ImGui::Checkbox("along gravity", &along)) {
    post_(CommandType::kSetDisturbance, static_cast<int>(D::kForceAlongGravity), along ? 1.0 : 0.0);
  }
  if (!along) {
    float d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] =
          static_cast<float>(shown_[static_cast<size_t>(D::kForceDirX) + static_cast<size_t>(a)]);
    }
    const DisturbanceInfo& x = Info(D::kForceDirX);
    if (ImGui::SliderFloat3("direction", d, static_cast<float>(x.min), static_cast<float>(x.max),
                            x.format)) {
      for (int a = 0; a < 3; ++a) {
        post_(CommandType::kSetDisturbance, static_cast<int>(D::kForceDirX) + a, d[a]);
      }
    }
  }
  Slider(D::kForceDuration, active);
  if (ImGui::Button("Step force")) post_(CommandType::kForceStep, 0, 0.0);
  on_item_("force_step");
  ImGui::SameLine();
  ImGui::Button("Hold force");
  on_item_("force_hold");
  const bool held = ImGui::IsItemActive();
  if (held != force_held_) {
    force_held_ = held;
    post_(CommandType::kSetDisturbance, static_cast<int>(D::kForceHeld), held ? 1.0 : 0.0);
  }
  ImGui::SameLine();
  if (ImGui::Button("Impulse")) post_(CommandType::kImpulse, 0, 0.0);
  on_item_("impulse");
  Slider(D::kImpulse, active);
  if (snap.f_ext.norm() > 0)
    ImGui::TextColored(ImVec4(1, 0.55f, 0.2f, 1), "applied %.1f N", snap.f_ext.norm());
}

}  // namespace armlab::ui
