// IK targets CSV reader: poses (finite, unit rotation) or a ModelError.
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "engine/model/pose_csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    for (const auto& T : armlab::ReadPoseCsv(in, "fuzz.csv")) {
      if (!T.matrix().allFinite()) std::abort();
      if (std::abs(T.linear().determinant() - 1.0) > 1e-6) std::abort();
    }
  } catch (const armlab::ModelError&) {
  }
  return 0;
}
