#include "engine/link/frame.h"

#include <cstring>

namespace armlab::link {

std::uint8_t Checksum(const std::uint8_t* frame, std::size_t total) {
  unsigned sum = 0;
  for (std::size_t i = 2; i + 1 < total; ++i) sum += frame[i];
  return static_cast<std::uint8_t>(~sum & 0xFFu);
}

std::size_t EncodeFrame(std::uint8_t cmd, std::uint8_t num, const std::uint8_t* data,
                        std::size_t data_size, std::uint8_t* out, std::size_t cap) {
  const std::size_t total = data_size + 6;
  if (data_size > kMaxPayload || cap < total) return 0;
  out[0] = kHeader0;
  out[1] = kHeader1;
  out[2] = static_cast<std::uint8_t>(total - 4);
  out[3] = cmd;
  out[4] = num;
  if (data_size > 0) std::memcpy(out + 5, data, data_size);
  out[total - 1] = Checksum(out, total);
  return total;
}

std::size_t EncodeWords(std::uint8_t cmd, std::uint8_t num, const std::uint16_t* words, int count,
                        std::uint8_t* out, std::size_t cap) {
  std::array<std::uint8_t, kMaxPayload> data{};
  if (count < 0 || static_cast<std::size_t>(count) * 2 > kMaxPayload) return 0;
  for (int i = 0; i < count; ++i) {
    data[2 * i] = static_cast<std::uint8_t>(words[i] >> 8);
    data[2 * i + 1] = static_cast<std::uint8_t>(words[i] & 0xFFu);
  }
  return EncodeFrame(cmd, num, data.data(), static_cast<std::size_t>(count) * 2, out, cap);
}

std::size_t EncodeMoveAll(const std::array<std::int16_t, kSlots>& targets, std::uint16_t time_10ms,
                          std::uint8_t* out, std::size_t cap) {
  std::array<std::uint16_t, kSlots + 1> words{};
  for (int i = 0; i < kSlots; ++i) words[i] = static_cast<std::uint16_t>(targets[i]);
  words[kSlots] = time_10ms;
  return EncodeWords(kCmdMoveAll, 0, words.data(), kSlots + 1, out, cap);
}

std::size_t EncodeRequest(std::uint8_t cmd, std::uint8_t num, std::uint8_t* out, std::size_t cap) {
  return EncodeFrame(cmd, num, nullptr, 0, out, cap);
}

std::size_t ReplyLength(std::uint8_t cmd) {
  switch (cmd) {
    case kCmdMoveAll:
    case kCmdServo:
    case kCmdReadPositions:
    case kCmdReadCurrents:
    case kCmdReadTempVolt:
    case kCmdStatus:
      return kSlotFrameLength;
    case kCmdVersion:
      return 11;
    default:
      return 0;
  }
}

std::size_t CommandLength(std::uint8_t cmd) {
  switch (cmd) {
    case kCmdMoveAll:
    case kCmdServo:
      return kSlotFrameLength;
    case kCmdReadPositions:
    case kCmdReadCurrents:
    case kCmdReadTempVolt:
    case kCmdVersion:
    case kCmdStatus:
      return 6;
    default:
      return 0;
  }
}

const char* ToString(ParseError e) {
  switch (e) {
    case ParseError::kNone:
      return "none";
    case ParseError::kGarbage:
      return "garbage bytes";
    case ParseError::kBadLength:
      return "wrong length";
    case ParseError::kUnknownCommand:
      return "unknown command";
    case ParseError::kBadChecksum:
      return "checksum mismatch";
  }
  return "?";
}

void FrameParser::Push(const std::uint8_t* data, std::size_t n) {
  if (n >= kCapacity) {  // keep only the newest bytes
    garbage_ += (end_ - begin_) + (n - kCapacity);
    data += n - kCapacity;
    n = kCapacity;
    begin_ = end_ = 0;
  }
  if (end_ + n > kCapacity) {
    const std::size_t used = end_ - begin_;
    if (used + n > kCapacity) {
      const std::size_t drop = used + n - kCapacity;
      garbage_ += drop;
      begin_ += drop;
    }
    std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
  }
  std::memcpy(buf_.data() + end_, data, n);
  end_ += n;
}

void FrameParser::Skip(std::size_t n, ParseError why) {
  begin_ += n;
  if (why == ParseError::kGarbage) {
    garbage_ += n;
  } else {
    last_error_ = why;
    ++rejected_;
    ++errors_[static_cast<int>(why) - 1];
  }
}

bool FrameParser::Next(Frame* out) {
  for (;;) {
    const std::size_t avail = end_ - begin_;
    if (avail < 2) {
      if (avail == 1 && buf_[begin_] != kHeader0) Skip(1, ParseError::kGarbage);
      return false;
    }
    const std::uint8_t* p = buf_.data() + begin_;
    if (p[0] != kHeader0 || p[1] != kHeader1) {
      // Skip up to the next possible header start.
      std::size_t i = 1;
      while (i < avail && p[i] != kHeader0) ++i;
      Skip(i, ParseError::kGarbage);
      continue;
    }
    if (avail < 4) return false;
    const std::uint8_t cmd = p[3];
    const std::size_t expected = side_ == Side::kReplies ? ReplyLength(cmd) : CommandLength(cmd);
    if (expected == 0) {
      Skip(1, ParseError::kUnknownCommand);
      continue;
    }
    if (static_cast<std::size_t>(p[2]) + 4 != expected) {
      Skip(1, ParseError::kBadLength);
      continue;
    }
    if (avail < expected) return false;
    if (Checksum(p, expected) != p[expected - 1]) {
      Skip(1, ParseError::kBadChecksum);
      continue;
    }
    out->cmd = cmd;
    out->num = p[4];
    out->payload_size = static_cast<std::uint8_t>(expected - 6);
    std::memcpy(out->payload.data(), p + 5, expected - 6);
    begin_ += expected;
    ++frames_;
    if (begin_ == end_) begin_ = end_ = 0;
    return true;
  }
}

}  // namespace armlab::link
