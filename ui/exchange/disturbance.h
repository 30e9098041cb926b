// The disturbance settings, declared once: the fields the session's disturbance state has
// (sim::Session::SetDisturbance / Disturbance take them; sim::DisturbanceField is this enum),
// each with its name (the state dump's, the Python module's, the Runs table's), unit, range,
// slider format and help as the Disturbances tab draws them. The session, the loop, the panel,
// the state dump and python/ read this table; nothing else lists the fields.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace armlab::ui {

enum class Disturbance : uint8_t {
  kCoulomb,            // N m, every joint: F = Fc sign(qd) + Fv qd
  kViscous,            // N m s/rad
  kSineAmplitude,      // N m: tau_d = A sin(w t + phase)
  kSineFrequency,      // rad/s
  kTorqueNoise,        // N m std
  kQNoise,             // rad std on the measured q
  kForceMagnitude,     // N, of the interactive tip force
  kForceAlongGravity,  // 0/1
  kForceDirX,
  kForceDirY,
  kForceDirZ,
  kForceDuration,  // s, of a step
  kImpulse,        // N s
  kForceHeld,      // 0/1 while the hold button is pressed: the held force is on
  kGrabStiffness,  // N/m, of the Ctrl + right-drag spring (Session::SetGrab)
  kCount
};
constexpr int kDisturbances = static_cast<int>(Disturbance::kCount);

// One field. label == nullptr: not a slider of its own (a checkbox, the direction's three
// components, the hold button's state).
struct DisturbanceInfo {
  Disturbance field;
  const char* name;    // "coulomb_Nm", ...
  const char* label;   // the slider's label in the Disturbances tab
  const char* unit;    // SI unit shown after the value ("" for none)
  const char* format;  // the value's printf format, without the unit
  double min, max;     // the slider's range
  bool log_scale;
  const char* help;  // the "(?)" after the slider (nullptr: none)
};

inline constexpr std::array<DisturbanceInfo, kDisturbances> kDisturbanceInfo = {{
    {Disturbance::kCoulomb, "coulomb_Nm", "Coulomb Fc", "N m", "%.2f", 0.0, 10.0, false,
     "Friction on every joint: F = Fc sign(qd) + Fv qd (plant side)."},
    {Disturbance::kViscous, "viscous_Nms", "viscous Fv", "N m s", "%.2f", 0.0, 5.0, false, nullptr},
    {Disturbance::kSineAmplitude, "tau_amp_Nm", "sine amplitude", "N m", "%.2f", 0.0, 10.0, false,
     "External torque on every joint: tau_d = A sin(w t)."},
    {Disturbance::kSineFrequency, "tau_freq_rad_s", "sine frequency", "rad/s", "%.2f", 0.1, 50.0,
     true, nullptr},
    {Disturbance::kTorqueNoise, "torque_noise_Nm", "torque noise", "N m", "%.3f", 0.0, 2.0, false,
     nullptr},
    {Disturbance::kQNoise, "q_noise_rad", "q noise", "rad", "%.5f", 0.0, 0.01, false,
     "Standard deviation of Gaussian noise on the measured joint angles."},
    {Disturbance::kForceMagnitude, "force_N", "magnitude", "N", "%.1f", 0.0, 200.0, false, nullptr},
    {Disturbance::kForceAlongGravity, "force_along_gravity", nullptr, "", "%.0f", 0.0, 1.0, false,
     nullptr},
    {Disturbance::kForceDirX, "force_dir_x", nullptr, "", "%.2f", -1.0, 1.0, false, nullptr},
    {Disturbance::kForceDirY, "force_dir_y", nullptr, "", "%.2f", -1.0, 1.0, false, nullptr},
    {Disturbance::kForceDirZ, "force_dir_z", nullptr, "", "%.2f", -1.0, 1.0, false, nullptr},
    {Disturbance::kForceDuration, "force_duration_s", "step duration", "s", "%.2f", 0.01, 5.0, true,
     nullptr},
    {Disturbance::kImpulse, "impulse_Ns", "impulse", "N s", "%.2f", 0.0, 5.0, false, nullptr},
    {Disturbance::kForceHeld, "force_held", nullptr, "", "%.0f", 0.0, 1.0, false, nullptr},
    {Disturbance::kGrabStiffness, "grab_stiffness_N_m", "grab stiffness", "N/m", "%.0f", 1.0,
     20000.0, true,
     "Ctrl + right-drag a link in the 3D view: a spring of this stiffness pulls the grabbed "
     "point towards the cursor's ray until the button is released. Logged as f_ext_link "
     "(N, base frame) at p_ext_link; it is part of the plant's rho and of rho_lumped."},
}};

// The table is in the enum's order (each row names its field, checked here).
constexpr bool DisturbanceTableInOrder() {
  for (int i = 0; i < kDisturbances; ++i) {
    if (static_cast<int>(kDisturbanceInfo[static_cast<std::size_t>(i)].field) != i) return false;
  }
  return true;
}
static_assert(DisturbanceTableInOrder(), "kDisturbanceInfo: one row per Disturbance, in order");

constexpr const DisturbanceInfo& Info(Disturbance d) {
  return kDisturbanceInfo[static_cast<std::size_t>(d)];
}

}  // namespace armlab::ui
