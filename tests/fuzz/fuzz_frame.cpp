// Frame decoder: arbitrary bytes, pushed in arbitrary chunks, on both sides. Every frame
// popped re-encodes to a frame with the same command, slot and data, and a valid checksum.
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "engine/link/frame.h"

using armlab::link::FrameParser;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const FrameParser::Side side =
      data[0] & 1 ? FrameParser::Side::kCommands : FrameParser::Side::kReplies;
  const std::size_t chunk = 1 + (data[0] >> 1);
  FrameParser p(side);
  armlab::link::Frame f;
  std::uint8_t buf[armlab::link::kMaxFrame];
  for (std::size_t i = 1; i < size; i += chunk) {
    p.Push(data + i, std::min(chunk, size - i));
    while (p.Next(&f)) {
      const std::size_t n = armlab::link::EncodeFrame(f.cmd, f.num, f.payload.data(),
                                                      f.payload_size, buf, sizeof buf);
      if (n != f.TotalLength()) std::abort();
      if (buf[n - 1] != armlab::link::Checksum(buf, n)) std::abort();
      if (f.payload_size && std::memcmp(buf + 5, f.payload.data(), f.payload_size) != 0)
        std::abort();
    }
    if (p.Buffered() > 4096) std::abort();
  }
  return 0;
}
