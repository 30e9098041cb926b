// Shared fixtures of the control tests.
#pragma once

#include <string>

#include "control/ik.h"
#include "control/trajectory.h"
#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"

namespace armlab::control::testing {

inline const ArmModel& Arm() {
  static const ArmModel m = [] {
    ArmModel a = LoadUrdf(std::string(ARMLAB_SOURCE_DIR) + "/assets/r7f_arm.urdf");
    a.gravity = R7Mapping::Fitted().Gravity();
    return a;
  }();
  return m;
}

// IK options for the paper's spiral: it lies outside the asset's joint limits (the real
// robot's), so the spiral is solved without them.
inline IkOptions SpiralIk() {
  IkOptions o;
  o.respect_limits = false;
  o.restarts = 30;
  return o;
}

// A seed on the spiral's solution branch at t = 0 (cold DLS with restarts from mid-range).
inline Eigen::VectorXd SpiralSeed(const ArmModel& m) {
  IkSolver s(m);
  CartesianState x;
  SpiralPath().Evaluate(0, &x);
  return s.Solve(x.pose, (m.LowerLimits() + m.UpperLimits()) / 2, SpiralIk()).q;
}

}  // namespace armlab::control::testing
