// Scenario parser: any text gives a Scenario or a ScenarioError (ModelError), nothing else;
// a parsed scenario is within the ranges the parser promises.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "app/lab/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const armlab::sim::Scenario s = armlab::sim::ParseScenario(
        text, "fuzz.json", std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios");
    if (!(s.duration_s > 0 && s.duration_s <= 3600) || !std::isfinite(s.rates.control_hz) ||
        std::llround(s.duration_s * s.rates.control_hz) < 1 || s.rates.substeps < 1)
      std::abort();
    // The work bound holds for the parsed scenario (the asset's 6 joints, or any other URDF's
    // at most kMaxSessionJoints).
    if (std::round(s.duration_s * s.rates.control_hz) * s.rates.substeps > s.max_work) std::abort();
  } catch (const armlab::ModelError&) {
  }
  return 0;
}
