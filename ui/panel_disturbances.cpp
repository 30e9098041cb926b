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

void LabUi::DrawDisturbances(const Snapshot& snap) {
  bool c = false;
  c |= SliderD("Coulomb Fc", &settings_.coulomb, 0.0, 10.0, "%.2f N m");
  HelpMarker("Friction on every joint: F = Fc sign(qd) + Fv qd (plant side).");
  c |= SliderD("viscous Fv", &settings_.viscous, 0.0, 5.0, "%.2f N m s");
  c |= SliderD("sine amplitude", &settings_.sine_amplitude, 0.0, 10.0, "%.2f N m");
  HelpMarker("External torque on every joint: tau_d = A sin(w t).");
  c |= SliderD("sine frequency", &settings_.sine_frequency, 0.1, 50.0, "%.2f rad/s", true);
  c |= SliderD("torque noise", &settings_.torque_noise, 0.0, 2.0, "%.3f N m");
  c |= SliderD("q noise", &settings_.q_noise, 0.0, 0.01, "%.5f rad");
  HelpMarker("Standard deviation of Gaussian noise on the measured joint angles.");
  c |= SliderD("model uncertainty", &settings_.uncertainty, -0.5, 2.0, "%+.2f");
  HelpMarker(
      "The controller's nominal model is the true one with every mass and inertia scaled "
      "by (1 + this); 0.5 is the paper's M + 0.5 M. Rebuilds the controller (its state resets).");
  ImGui::Separator();
  ImGui::TextUnformatted("End-effector force");
  c |= SliderD("magnitude", &settings_.force_magnitude, 0.0, 200.0, "%.1f N");
  Remember("force_magnitude");
  c |= ImGui::Checkbox("along gravity", &settings_.force_along_gravity);
  if (!settings_.force_along_gravity) {
    float d[3] = {static_cast<float>(settings_.force_direction.x()),
                  static_cast<float>(settings_.force_direction.y()),
                  static_cast<float>(settings_.force_direction.z())};
    if (ImGui::SliderFloat3("direction", d, -1.f, 1.f, "%.2f")) {
      settings_.force_direction = Eigen::Vector3d(d[0], d[1], d[2]);
      c = true;
    }
  }
  c |= SliderD("step duration", &settings_.force_duration, 0.01, 5.0, "%.2f s", true);
  if (ImGui::Button("Step force")) Post(CommandType::kForceStep);
  Remember("force_step");
  ImGui::SameLine();
  ImGui::Button("Hold force");
  Remember("force_hold");
  const bool held = ImGui::IsItemActive();
  if (held != settings_.force_held) {
    settings_.force_held = held;
    c = true;
  }
  ImGui::SameLine();
  if (ImGui::Button("Impulse")) Post(CommandType::kImpulse);
  Remember("impulse");
  c |= SliderD("impulse", &settings_.impulse, 0.0, 5.0, "%.2f N s");
  if (snap.f_ext.norm() > 0)
    ImGui::TextColored(ImVec4(1, 0.55f, 0.2f, 1), "applied %.1f N", snap.f_ext.norm());
  if (c) Changed();
}

}  // namespace armlab::ui
