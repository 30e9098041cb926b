// The entry of the fuzzers of checksummed files (state files, reference files): each input is
// tried as it is (the checksum almost always refuses it) and with its trailing CRC-32 made
// right, so that the parser behind the checksum is fuzzed too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "engine/model/input_file.h"

namespace armlab::fuzz {

template <class Check>
void AsIsAndWithCrc(const std::uint8_t* data, std::size_t size, Check check) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  check(bytes);
  if (bytes.size() >= 4) {
    const std::uint32_t crc = armlab::Crc32(bytes.data(), bytes.size() - 4);
    std::memcpy(bytes.data() + bytes.size() - 4, &crc, 4);
    check(bytes);
  }
}

}  // namespace armlab::fuzz
