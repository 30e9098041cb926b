// Emulator fault-spec parser (armlab emu --faults): a list of faults or a LinkError.
#include <cstdint>
#include <string>

#include "engine/link/emulator.h"
#include "engine/link/link_error.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    armlab::link::ParseFaultSpec(std::string(reinterpret_cast<const char*>(data), size));
  } catch (const armlab::link::LinkError&) {
  }
  return 0;
}
