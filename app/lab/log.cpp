#include "app/lab/log.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "app/lab/number_format.h"

namespace armlab::sim {

void Log::Configure(int columns, size_t capacity, bool ring) {
  columns_ = columns;
  capacity_ = capacity;
  ring_ = ring;
  data_.assign(static_cast<size_t>(columns) * capacity, 0.0);
  Clear();
}

void Log::Clear() { count_ = head_ = 0; }

void Log::DropNewest(size_t rows) { count_ -= std::min(rows, count_); }

double* Log::NewRow() {
  if (capacity_ == 0) return nullptr;
  size_t slot;
  if (count_ < capacity_) {
    slot = (head_ + count_) % capacity_;
    ++count_;
  } else {
    if (!ring_) return nullptr;
    slot = head_;
    head_ = (head_ + 1) % capacity_;
  }
  return data_.data() + slot * static_cast<size_t>(columns_);
}

const double* Log::Row(size_t i) const {
  return data_.data() + ((head_ + i) % capacity_) * static_cast<size_t>(columns_);
}

void Log::WriteCsv(const std::string& path, const std::vector<std::string>& names) const {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  // 1 MiB buffer: a run's 11 MB log in ~11 write calls instead of ~2,700 of 4 KiB.
  std::vector<char> buffer(size_t{1} << 20);
  std::setvbuf(f, buffer.data(), _IOFBF, buffer.size());
  WriteCsvHeader(f, names);
  for (size_t i = 0; i < count_; ++i) WriteCsvRow(f, Row(i), columns_);
  const bool failed = std::ferror(f) != 0;
  if (std::fclose(f) != 0 || failed) throw std::runtime_error("cannot write " + path);
}

void WriteCsvHeader(std::FILE* f, const std::vector<std::string>& names) {
  for (size_t c = 0; c < names.size(); ++c) std::fprintf(f, c ? ",%s" : "%s", names[c].c_str());
  std::fputc('\n', f);
}

// 10 significant digits per value (number_format.h: the former %.10g precision at a fraction
// of printf's or the shortest round-trip's cost); one fwrite per row into the FILE's buffer.
void WriteCsvRow(std::FILE* f, const double* row, int columns) {
  char buf[32 * 64];
  char* p = buf;
  char* const end = buf + sizeof buf;
  for (int c = 0; c < columns; ++c) {
    if (end - p < 32) {
      std::fwrite(buf, 1, static_cast<size_t>(p - buf), f);
      p = buf;
    }
    if (c) *p++ = ',';
    p = WriteSignificant(p, row[c]);
  }
  *p++ = '\n';
  std::fwrite(buf, 1, static_cast<size_t>(p - buf), f);
}

int LogLayout::Column(const std::string& name) const {
  for (size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

LogLayout MakeLayout(int n) {
  LogLayout L;
  L.channels = RecordChannels(n);
  for (const Channel& c : L.channels) L.names.push_back(c.name);
  auto first = [&](const char* key) {
    for (size_t i = 0; i < L.channels.size(); ++i) {
      if (L.channels[i].key == key) return static_cast<int>(i);
    }
    return -1;
  };
  L.time = first("t");
  L.q_d = first("q_d"), L.q = first("q"), L.qd_d = first("qd_d"), L.qd = first("qd");
  L.e = first("e"), L.p_d = first("p_d"), L.p = first("p"), L.quat_d = first("R_d");
  L.quat = first("R"), L.e_p = first("e_p"), L.e_rot = first("e_rot"), L.tau = first("tau");
  L.rho_hat = first("rho_hat"), L.rho_lumped = first("rho_lumped"), L.rho = first("rho"),
  L.f_hat = first("f_hat");
  L.f = first("f"), L.r = first("r"), L.w_norm = first("w_norm"), L.f_ext = first("f_ext");
  return L;
}

}  // namespace armlab::sim
