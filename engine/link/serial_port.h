// POSIX serial port for the controller board: 1,000,000 baud through termios2 / BOTHER (plain
// termios has no B1000000 on every libc), 8N1, raw, no flow control, poll()-based timeouts.
// Works the same on a pseudo-terminal (the emulator). No allocation after Open().
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace armlab::link {

enum class IoStatus { kOk, kTimeout, kHangUp, kError };

class SerialPort {
 public:
  static constexpr int kBaud = 1000000;
  SerialPort() = default;
  ~SerialPort() { Close(); }
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;

  // Opens and configures the port. Throws LinkError naming the device and the errno text.
  void Open(const std::string& path, int baud = kBaud);
  // Takes over a connected stream that is not a terminal (the in-process emulator's socket
  // pair, emulator.h): no line settings; `label` names it in messages.
  void Adopt(int fd, const std::string& label);
  void Close();
  bool IsOpen() const { return fd_ >= 0; }
  const std::string& path() const { return path_; }

  // Writes all n bytes within timeout_s.
  IoStatus Write(const std::uint8_t* data, std::size_t n, double timeout_s);
  // Waits up to timeout_s for bytes, then reads what is there (at most cap). *got = 0 on
  // timeout. kHangUp when the other end went away (POLLHUP, EIO, device removed).
  IoStatus Read(std::uint8_t* buf, std::size_t cap, std::size_t* got, double timeout_s);
  // Drops unread input (tcflush TCIFLUSH; an adopted stream: reads what is there), as the
  // vendor driver does before each command.
  void FlushInput();
  // errno of the last failed call (0 if none).
  int last_errno() const { return last_errno_; }

 private:
  int fd_ = -1;
  int last_errno_ = 0;
  bool terminal_ = false;  // Open()ed; false: Adopt()ed
  std::string path_;
};

}  // namespace armlab::link
