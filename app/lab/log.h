// The log: the column layout (one column per scalar of the tick record), the preallocated row
// table, and the one CSV writer of the project.
#pragma once

#include <cstddef>
#include <cstdio>
#include <string>
#include <vector>

#include "app/lab/record.h"

namespace armlab::sim {

// Column layout of the log: one column per Channel of the tick record (app/lab/record.h),
// SI units in the names. The ints are the first column of each block, for readers by index.
// Joint blocks (see Sample): rho the plant's own disturbance, rho_lumped what the observer
// estimates, f the true f(x) with the friction the plant applied.
struct LogLayout {
  std::vector<Channel> channels;   // the record's scalars, in column order
  std::vector<std::string> names;  // channels[i].name
  int time = 0;
  int q_d = -1, q = -1, qd_d = -1, qd = -1, e = -1;  // first column of each joint block
  int p_d = -1, p = -1, quat_d = -1, quat = -1, e_p = -1, e_rot = -1;                 // Cartesian
  int tau = -1, rho_hat = -1, rho_lumped = -1, rho = -1, f_hat = -1, f = -1, r = -1;  // joints
  int w_norm = -1;                            // 4 columns: M, C, G, F
  int f_ext = -1;                             // 3 columns: applied tip force (N), base frame
  int Column(const std::string& name) const;  // -1 when absent
};
LogLayout MakeLayout(int dof);

// Writes a header and rows of doubles as CSV (10 significant digits, number_format.h): the one
// CSV writer of the project (Log::WriteCsv and the GUI's recorder use it). Throws
// std::runtime_error naming the path.
void WriteCsvHeader(std::FILE* f, const std::vector<std::string>& names);
void WriteCsvRow(std::FILE* f, const double* row, int columns);

// What the session hands every log row to as it records it (SessionOptions::log_observer), on
// the stepping thread: a log streamed to disk (log_stream.h). Must not throw.
class LogObserver {
 public:
  virtual ~LogObserver() = default;
  virtual void OnRow(const double* row) noexcept = 0;  // LogLayout's columns, one per tick
  virtual void OnReset() noexcept = 0;                 // Session::Reset: the rows start again
};

// A preallocated table of rows (row-major doubles). Ring buffer when `ring` (the GUI):
// the oldest rows are overwritten; otherwise full means further rows are dropped.
class Log {
 public:
  void Configure(int columns, size_t capacity, bool ring);
  void Clear();
  double* NewRow();  // nullptr when full and not a ring
  size_t rows() const { return count_; }
  int columns() const { return columns_; }
  const double* Row(size_t i) const;  // 0 = oldest kept row
  void WriteCsv(const std::string& path, const std::vector<std::string>& names) const;

 private:
  std::vector<double> data_;
  int columns_ = 0;
  size_t capacity_ = 0, count_ = 0, head_ = 0;
  bool ring_ = false;
};

}  // namespace armlab::sim
