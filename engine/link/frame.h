// The SEED controller-board frame: FD DF LEN CMD NUM DATA... SUM.
//   LEN = total length - 4; NUM = 0 for all slots or a slot number; DATA = big-endian 16-bit
//   words; SUM = low byte of the bitwise NOT of the sum of bytes [2 .. total-2].
// Examples: FD DF 02 41 00 BC (read all positions), FD DF 02 52 00 AB (read status).
// Everything here is allocation free (fixed buffers) so it runs in the link thread.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

namespace armlab::link {

constexpr std::uint8_t kHeader0 = 0xFD;
constexpr std::uint8_t kHeader1 = 0xDF;
constexpr int kSlots = 30;                  // int16 slots per board
constexpr std::int16_t kSlotKeep = 0x7FFF;  // "leave this slot alone" in 0x14
constexpr std::size_t kMaxPayload = 253;    // LEN <= 255 and LEN counts CMD and NUM
constexpr std::size_t kMaxFrame = kMaxPayload + 6;
constexpr std::size_t kSlotFrameLength = 68;  // header(5) + 31 words + SUM

enum Command : std::uint8_t {
  kCmdSetCurrent = 0x01,
  kCmdMoveAll = 0x14,  // 30 targets + time word (10 ms units); reply 30 positions + status
  kCmdServo = 0x21,    // 30 words 1 on / 0 off / 0x7FFF keep + 1 spare word
  kCmdHandScript = 0x22,
  kCmdReadPositions = 0x41,  // reply: 30 positions + status word
  kCmdReadCurrents = 0x42,   // reply: 30 currents + status word
  kCmdReadTempVolt = 0x43,   // reply: 30 temperatures (deg C) + supply voltage (0.01 V)
  kCmdVersion = 0x51,        // reply: 5 version bytes (11-byte frame)
  kCmdStatus = 0x52,         // reply: 30 per-slot status words + board status; NUM 0xFF clears
};

// Status bits of one CAN bus (the low byte is CAN2, the high byte CAN1).
enum StatusBit : std::uint16_t {
  kStatusConnection = 1u << 0,
  kStatusCalibration = 1u << 1,
  kStatusMotor = 1u << 2,  // servo off / motor status
  kStatusTemperature = 1u << 3,
  kStatusResponse = 1u << 4,
  kStatusStepOut = 1u << 5,
  kStatusProtectiveStop = 1u << 6,
  kStatusPower = 1u << 7,
};

struct Frame {
  std::uint8_t cmd = 0;
  std::uint8_t num = 0;
  std::uint8_t payload_size = 0;  // bytes of DATA
  std::array<std::uint8_t, kMaxPayload> payload{};

  std::size_t TotalLength() const { return payload_size + 6u; }
  int WordCount() const { return payload_size / 2; }
  std::uint16_t Word(int i) const {
    return static_cast<std::uint16_t>((payload[2 * i] << 8) | payload[2 * i + 1]);
  }
};

// Checksum of a complete frame of `total` bytes (SUM itself excluded).
std::uint8_t Checksum(const std::uint8_t* frame, std::size_t total);

// Writes FD DF LEN CMD NUM DATA SUM into out (capacity cap). Returns the frame length, or 0
// when it does not fit (payload > kMaxPayload or cap too small).
std::size_t EncodeFrame(std::uint8_t cmd, std::uint8_t num, const std::uint8_t* data,
                        std::size_t data_size, std::uint8_t* out, std::size_t cap);
// A frame whose DATA is big-endian 16-bit words.
std::size_t EncodeWords(std::uint8_t cmd, std::uint8_t num, const std::uint16_t* words, int count,
                        std::uint8_t* out, std::size_t cap);
// 0x14: 30 slot targets and the move time in 10 ms units (68 bytes).
std::size_t EncodeMoveAll(const std::array<std::int16_t, kSlots>& targets, std::uint16_t time_10ms,
                          std::uint8_t* out, std::size_t cap);
// A 6-byte request with no data (0x41, 0x42, 0x43, 0x51, 0x52).
std::size_t EncodeRequest(std::uint8_t cmd, std::uint8_t num, std::uint8_t* out, std::size_t cap);

// The expected total length of a board reply / a host command with this command byte, or 0
// when the command is unknown.
std::size_t ReplyLength(std::uint8_t cmd);
std::size_t CommandLength(std::uint8_t cmd);

enum class ParseError : std::uint8_t {
  kNone,
  kGarbage,         // bytes before a header
  kBadLength,       // LEN does not match the command's length
  kUnknownCommand,  // a command byte this side does not expect
  kBadChecksum,
};
const char* ToString(ParseError e);

// Streaming parser: push bytes as they arrive, pop verified frames. A frame is accepted only
// with the header, a known command, the length that command must have and a correct
// checksum; anything else is skipped one byte at a time so that the parser resynchronises on
// the next header (a truncated frame followed by a good one loses only the truncated one).
class FrameParser {
 public:
  enum class Side { kReplies, kCommands };  // which length table to verify against
  explicit FrameParser(Side side) : side_(side) {}

  // Appends bytes; when the buffer is full the oldest bytes are dropped (counted as garbage).
  void Push(const std::uint8_t* data, std::size_t n);
  // Pops the next verified frame into *out. Returns false when more bytes are needed.
  bool Next(Frame* out);
  void Clear() { begin_ = end_ = 0; }
  std::size_t Buffered() const { return end_ - begin_; }

  std::uint64_t frames() const { return frames_; }
  std::uint64_t rejected() const { return rejected_; }  // bad length/command/checksum
  std::uint64_t garbage_bytes() const { return garbage_; }
  std::uint64_t checksum_errors() const { return errors_[3]; }
  std::uint64_t length_errors() const { return errors_[1]; }
  std::uint64_t unknown_commands() const { return errors_[2]; }
  // The last rejected header (garbage bytes do not change it).
  ParseError last_error() const { return last_error_; }

 private:
  static constexpr std::size_t kCapacity = 2048;
  void Skip(std::size_t n, ParseError why);

  Side side_;
  std::array<std::uint8_t, kCapacity> buf_{};
  std::size_t begin_ = 0;
  std::size_t end_ = 0;
  std::uint64_t frames_ = 0;
  std::uint64_t rejected_ = 0;
  std::uint64_t garbage_ = 0;
  std::array<std::uint64_t, 4> errors_{};  // by ParseError - 1
  ParseError last_error_ = ParseError::kNone;
};

}  // namespace armlab::link
