// Fitting the paper's D-H chain to the real robot's URDF chain (see r7_mapping.h).
#pragma once

#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"

namespace armlab {

// Residual of a mapping over `samples` seeded random D-H configurations in [-1, 1] rad:
// RMS tip position error (m) and rotation error (rad) of base * T_dh * tool vs T_real.
void R7MappingResidual(const R7Mapping& m, const ArmModel& dh, const ArmModel& real, int samples,
                       unsigned seed, double* rms_m, double* rms_rad);

// Levenberg-Marquardt over the 12 transform parameters and 6 offsets for each of the 64 sign
// patterns, from `restarts` seeded random starts each; returns the best fit with residuals.
R7Mapping FitR7Mapping(const ArmModel& dh, const ArmModel& real, int restarts, unsigned seed);

}  // namespace armlab
