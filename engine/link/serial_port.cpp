#include "engine/link/serial_port.h"

// termios2 / BOTHER come from the kernel headers; <termios.h> must not be included here.
#include <asm/termbits.h>
#include <fcntl.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

#include "engine/link/link_error.h"

namespace armlab::link {
namespace {

int TimeoutMs(double timeout_s) {
  if (!(timeout_s > 0.0)) return 0;
  return static_cast<int>(timeout_s * 1000.0 + 0.999);
}

bool IsHangUpErrno(int e) {
  return e == EIO || e == ENXIO || e == ENODEV || e == EBADF || e == EPIPE || e == ECONNRESET;
}

}  // namespace

void SerialPort::Open(const std::string& path, int baud) {
  Close();
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw LinkError("serial port " + path + ": cannot open: " + std::strerror(errno));
  }
  struct termios2 tio {};
  if (::ioctl(fd, TCGETS2, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    throw LinkError("serial port " + path + ": not a terminal (TCGETS2): " + std::strerror(e));
  }
  // Raw 8N1, no flow control, receiver on, modem lines ignored.
  tio.c_iflag &= ~static_cast<tcflag_t>(IGNBRK | BRKINT | PARMRK | ISTRIP | INLCR | IGNCR | ICRNL |
                                        IXON | IXOFF | IXANY | INPCK);
  tio.c_oflag &= ~static_cast<tcflag_t>(OPOST);
  tio.c_lflag &= ~static_cast<tcflag_t>(ECHO | ECHONL | ICANON | ISIG | IEXTEN);
  tio.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS | CBAUD);
  tio.c_cflag |= CS8 | CREAD | CLOCAL | BOTHER;
  tio.c_ispeed = static_cast<speed_t>(baud);
  tio.c_ospeed = static_cast<speed_t>(baud);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::ioctl(fd, TCSETS2, &tio) != 0) {
    const int e = errno;
    ::close(fd);
    throw LinkError("serial port " + path + ": cannot set " + std::to_string(baud) +
                    " baud 8N1 raw (TCSETS2): " + std::strerror(e));
  }
  ::ioctl(fd, TCFLSH, TCIOFLUSH);
  fd_ = fd;
  path_ = path;
  terminal_ = true;
  last_errno_ = 0;
}

void SerialPort::Adopt(int fd, const std::string& label) {
  Close();
  if (fd < 0) throw LinkError("serial port " + label + ": no stream to adopt");
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  fd_ = fd;
  path_ = label;
  terminal_ = false;
  last_errno_ = 0;
}

void SerialPort::Close() {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

IoStatus SerialPort::Write(const std::uint8_t* data, std::size_t n, double timeout_s) {
  if (fd_ < 0) return IoStatus::kHangUp;
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::microseconds(static_cast<long>(timeout_s * 1e6));
  std::size_t done = 0;
  while (done < n) {
    // An adopted stream (a socket) whose other end closed fails with EPIPE, not SIGPIPE.
    const ssize_t w = terminal_ ? ::write(fd_, data + done, n - done)
                                : ::send(fd_, data + done, n - done, MSG_NOSIGNAL);
    if (w > 0) {
      done += static_cast<std::size_t>(w);
      continue;
    }
    if (w < 0 && errno == EINTR) continue;
    if (w < 0 && errno != EAGAIN) {
      last_errno_ = errno;
      return IsHangUpErrno(errno) ? IoStatus::kHangUp : IoStatus::kError;
    }
    const auto left = std::chrono::duration<double>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0.0) return IoStatus::kTimeout;
    pollfd p{fd_, POLLOUT, 0};
    const int r = ::poll(&p, 1, TimeoutMs(left.count()));
    if (r > 0 && (p.revents & (POLLHUP | POLLERR | POLLNVAL))) return IoStatus::kHangUp;
  }
  return IoStatus::kOk;
}

IoStatus SerialPort::Read(std::uint8_t* buf, std::size_t cap, std::size_t* got, double timeout_s) {
  *got = 0;
  if (fd_ < 0) return IoStatus::kHangUp;
  pollfd p{fd_, POLLIN, 0};
  int r;
  do {
    r = ::poll(&p, 1, TimeoutMs(timeout_s));
  } while (r < 0 && errno == EINTR);
  if (r < 0) {
    last_errno_ = errno;
    return IoStatus::kError;
  }
  if (r == 0) return IoStatus::kTimeout;
  if (p.revents & POLLNVAL) return IoStatus::kHangUp;
  if (p.revents & POLLIN) {
    const ssize_t n = ::read(fd_, buf, cap);
    if (n > 0) {
      *got = static_cast<std::size_t>(n);
      return IoStatus::kOk;
    }
    if (n == 0) return IoStatus::kHangUp;  // EOF: the other end closed
    if (errno == EAGAIN || errno == EINTR) return IoStatus::kTimeout;
    last_errno_ = errno;
    return IsHangUpErrno(errno) ? IoStatus::kHangUp : IoStatus::kError;
  }
  if (p.revents & (POLLHUP | POLLERR)) return IoStatus::kHangUp;
  return IoStatus::kTimeout;
}

void SerialPort::FlushInput() {
  if (fd_ < 0) return;
  if (terminal_) {
    ::ioctl(fd_, TCFLSH, TCIFLUSH);
    return;
  }
  std::uint8_t drop[256];
  while (::read(fd_, drop, sizeof drop) > 0) {
  }
}

}  // namespace armlab::link
