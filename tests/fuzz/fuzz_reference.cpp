// Reference files (app/lab/reference_file.cpp, `armlab run --reference`): every input is
// refused with a ScenarioError, read as another key (nullptr), or gives a reference of the
// right shape holding finite numbers only. Each input is tried as it is (the checksum almost
// always refuses it) and with its trailing CRC-32 made right, so that the parser behind the
// checksum is fuzzed too.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>

#include "app/lab/session.h"
#include "engine/model/input_file.h"
#include "with_crc.h"

namespace {

// The key of the seed in tests/fuzz/corpus/reference (5 ticks at 1 kHz).
const char kKey[] = R"({"control_hz":1000.0,"duration_s":0.005})";

void Check(const std::string& bytes) {
  try {
    const auto ref = armlab::sim::ParseReferenceFile(bytes, "fuzz.bin", kKey);
    if (!ref) return;
    const size_t n = ref->size();
    if (n == 0 || ref->q.size() != n || ref->qd.size() != n || ref->qdd.size() != n ||
        ref->p.size() != n || ref->R.size() != n || !(ref->dt > 0))
      std::abort();
    for (size_t k = 0; k < n; ++k) {
      if (!std::isfinite(ref->t[k]) || !ref->q[k].allFinite() || !ref->qd[k].allFinite() ||
          !ref->qdd[k].allFinite() || !ref->p[k].allFinite() || !ref->R[k].coeffs().allFinite())
        std::abort();
      if (ref->q[k].size() != ref->q[0].size()) std::abort();
    }
  } catch (const armlab::sim::ScenarioError&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  armlab::fuzz::AsIsAndWithCrc(data, size, Check);
  return 0;
}
