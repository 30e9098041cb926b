// The Disturbances tab: friction, joint torque, noise, model uncertainty, tip force.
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

// Every value drawn here is the session's (Snapshot::disturbance); a widget's edit goes out as
// a kSetDisturbance command and comes back in the next snapshot.
void LabUi::DrawDisturbances(const Snapshot& snap) {
  using D = Disturbance;
  auto& shown = dist_shown_;
  for (int i = 0; i < kDisturbances; ++i) {
    if (i != dist_active_) shown[static_cast<size_t>(i)] = snap.disturbance[static_cast<size_t>(i)];
  }
  if (dist_active_ != kUncertaintyWidget) {
    uncertainty_shown_ = snap.uncertainty_is_pending ? snap.uncertainty_pending : snap.uncertainty;
  }
  int active = -1;
  auto slider = [&](const char* label, D d, double lo, double hi, const char* fmt,
                    bool log_scale = false) {
    double& v = shown[static_cast<size_t>(d)];
    if (SliderD(label, &v, lo, hi, fmt, log_scale)) {
      Post(CommandType::kSetDisturbance, static_cast<int>(d), v);
    }
    if (ImGui::IsItemActive()) active = static_cast<int>(d);
  };
  slider("Coulomb Fc", D::kCoulomb, 0.0, 10.0, "%.2f N m");
  HelpMarker("Friction on every joint: F = Fc sign(qd) + Fv qd (plant side).");
  slider("viscous Fv", D::kViscous, 0.0, 5.0, "%.2f N m s");
  slider("sine amplitude", D::kSineAmplitude, 0.0, 10.0, "%.2f N m");
  HelpMarker("External torque on every joint: tau_d = A sin(w t).");
  slider("sine frequency", D::kSineFrequency, 0.1, 50.0, "%.2f rad/s", true);
  slider("torque noise", D::kTorqueNoise, 0.0, 2.0, "%.3f N m");
  slider("q noise", D::kQNoise, 0.0, 0.01, "%.5f rad");
  HelpMarker("Standard deviation of Gaussian noise on the measured joint angles.");
  if (SliderD("model uncertainty", &uncertainty_shown_, -0.5, 2.0, "%+.2f")) {
    Post(CommandType::kSetUncertainty, 0, uncertainty_shown_);
  }
  if (ImGui::IsItemActive()) active = kUncertaintyWidget;
  Remember("uncertainty");
  HelpMarker(
      "The controller's nominal model is the true one with every mass and inertia scaled "
      "by (1 + this); 0.5 is the paper's M + 0.5 M, below 0 a nominal model lighter than the "
      "arm. Rebuilds the controller (its state resets) once the slider rests.");
  if (snap.uncertainty_is_pending)
    ImGui::TextDisabled("applying %+.2f ...", snap.uncertainty_pending);
  ImGui::Separator();
  ImGui::TextUnformatted("End-effector force");
  slider("magnitude", D::kForceMagnitude, 0.0, 200.0, "%.1f N");
  Remember("force_magnitude");
  bool along = shown[static_cast<size_t>(D::kForceAlongGravity)] != 0.0;
  if (ImGui::Checkbox("along gravity", &along)) {
    Post(CommandType::kSetDisturbance, static_cast<int>(D::kForceAlongGravity), along ? 1.0 : 0.0);
  }
  if (!along) {
    float d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = static_cast<float>(shown[static_cast<size_t>(D::kForceDirX) + static_cast<size_t>(a)]);
    }
    if (ImGui::SliderFloat3("direction", d, -1.f, 1.f, "%.2f")) {
      for (int a = 0; a < 3; ++a) {
        Post(CommandType::kSetDisturbance, static_cast<int>(D::kForceDirX) + a, d[a]);
      }
    }
  }
  slider("step duration", D::kForceDuration, 0.01, 5.0, "%.2f s", true);
  if (ImGui::Button("Step force")) Post(CommandType::kForceStep);
  Remember("force_step");
  ImGui::SameLine();
  ImGui::Button("Hold force");
  Remember("force_hold");
  const bool held = ImGui::IsItemActive();
  if (held != force_held_) {
    force_held_ = held;
    Post(CommandType::kSetDisturbance, static_cast<int>(D::kForceHeld), held ? 1.0 : 0.0);
  }
  ImGui::SameLine();
  if (ImGui::Button("Impulse")) Post(CommandType::kImpulse);
  Remember("impulse");
  slider("impulse", D::kImpulse, 0.0, 5.0, "%.2f N s");
  if (snap.f_ext.norm() > 0)
    ImGui::TextColored(ImVec4(1, 0.55f, 0.2f, 1), "applied %.1f N", snap.f_ext.norm());
  ImGui::Separator();
  ImGui::TextUnformatted("Mouse perturbation");
  slider("grab stiffness", D::kGrabStiffness, 1.0, 20000.0, "%.0f N/m", true);
  Remember("grab_stiffness");
  HelpMarker(
      "Ctrl + right-drag a link in the 3D view: a spring of this stiffness pulls the grabbed "
      "point towards the cursor's ray until the button is released. Logged as f_ext_link "
      "(N, base frame) at p_ext_link; it is part of the plant's rho and of rho_lumped.");
  if (snap.link_body >= 0)
    ImGui::TextColored(ImVec4(0.95f, 0.45f, 0.9f, 1), "pulling %.1f N", snap.f_link.norm());
  dist_active_ = active;
}

}  // namespace armlab::ui
