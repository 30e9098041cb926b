#include "engine/model/input_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace armlab {
namespace {

std::string Mib(std::size_t bytes) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / double(kMiB));
  return buf;
}

const char* NotRegular(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "not a regular file";
}

struct Fd {
  int fd = -1;
  ~Fd() {
    if (fd >= 0) ::close(fd);
  }
};

// Opens without blocking (a FIFO without a writer, a terminal) and checks what was opened, so
// that the check and the read see the same file.
bool Open(const std::string& path, const InputKind& kind, bool optional, Fd* f, struct stat* st) {
  f->fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_NOCTTY | O_CLOEXEC);
  if (f->fd < 0) {
    const int err = errno;
    if (optional && err == ENOENT) return false;
    throw InputFileError(path + ": cannot open the " + kind.what + " (" + std::strerror(err) + ")");
  }
  if (::fstat(f->fd, st) != 0) {
    throw InputFileError(path + ": cannot read the " + kind.what + " (" + std::strerror(errno) +
                         ")");
  }
  if (!S_ISREG(st->st_mode)) {
    throw InputFileError(path + ": the " + kind.what + " is " + NotRegular(st->st_mode) +
                         ", not a regular file");
  }
  if (static_cast<std::uint64_t>(st->st_size) > kind.max_bytes) {
    throw InputFileError(path + ": the " + kind.what + " is " +
                         Mib(static_cast<std::size_t>(st->st_size)) + ", more than the " +
                         Mib(kind.max_bytes) + " armlab reads as a " + kind.what);
  }
  return true;
}

std::optional<std::string> Read(const std::string& path, const InputKind& kind, bool optional) {
  Fd f;
  struct stat st {};
  if (!Open(path, kind, optional, &f, &st)) return std::nullopt;
  auto read_some = [&](char* to, std::size_t size) -> std::size_t {
    while (true) {
      const ssize_t n = ::read(f.fd, to, size);
      if (n >= 0) return static_cast<std::size_t>(n);
      if (errno != EINTR) {
        throw InputFileError(path + ": cannot read the " + kind.what + " (" + std::strerror(errno) +
                             ")");
      }
    }
  };
  std::string text(static_cast<std::size_t>(st.st_size), '\0');
  std::size_t at = 0;
  while (at < text.size()) {
    const std::size_t n = read_some(text.data() + at, text.size() - at);
    if (n == 0) break;
    at += n;
  }
  text.resize(at);
  // A file that grew since fstat (or reports size 0, as /proc does): read on, up to the cap.
  char buf[65536];
  for (bool more = at == text.size(); more;) {
    const std::size_t n = read_some(buf, sizeof buf);
    more = n > 0;
    text.append(buf, n);
    if (text.size() > kind.max_bytes) {
      throw InputFileError(path + ": the " + kind.what + " grew beyond the " + Mib(kind.max_bytes) +
                           " armlab reads as a " + kind.what);
    }
  }
  return text;
}

std::array<std::array<std::uint32_t, 256>, 8> MakeCrcTables() {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    t[0][i] = c;
  }
  for (std::uint32_t i = 0; i < 256; ++i) {
    for (std::size_t s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
  }
  return t;
}

}  // namespace

std::string ReadInputFile(const std::string& path, const InputKind& kind) {
  return *Read(path, kind, false);
}

std::optional<std::string> ReadInputFileIfExists(const std::string& path, const InputKind& kind) {
  return Read(path, kind, true);
}

void CheckInputFile(const std::string& path, const InputKind& kind) {
  Fd f;
  struct stat st {};
  Open(path, kind, false, &f, &st);
}

std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc) {
  static const auto t = MakeCrcTables();
  const auto* p = static_cast<const unsigned char*>(data);
  crc = ~crc;
  // Slicing by 8: eight table lookups a word instead of one a byte.
  while (size >= 8) {
    const std::uint32_t lo = crc ^ (std::uint32_t{p[0]} | std::uint32_t{p[1]} << 8 |
                                    std::uint32_t{p[2]} << 16 | std::uint32_t{p[3]} << 24);
    crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
          t[3][p[4]] ^ t[2][p[5]] ^ t[1][p[6]] ^ t[0][p[7]];
    p += 8;
    size -= 8;
  }
  while (size--) crc = (crc >> 8) ^ t[0][(crc ^ *p++) & 0xFF];
  return ~crc;
}

}  // namespace armlab
