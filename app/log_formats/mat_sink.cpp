// log.mat: MAT v5 without compression (MATLAB's -v6), written at Close (see
// app/lab/log_sink.h). A MAT v5 variable is one element written whole, and matio appends to a
// variable only in v7.3 files (Mat_VarWriteAppend: HDF5 inside, which scipy.io.loadmat does not
// read), so the rows are streamed to a temporary file beside the log (NAME.rows.tmp) in blocks
// of kBlockRows rows, column-major within a block; Close writes units, info and gains with
// matio, then appends the struct `log` itself (mat_log_element.cpp) column by column from the
// blocks. Memory: one block (kBlockRows x columns doubles), whatever the run's length.
#include <matio.h>
#include <unistd.h>

#include <cctype>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/log_formats/sinks.h"

namespace armlab::log_formats {
namespace {

using sim::LogAttributes;
using sim::SinkColumn;

// A MAT v5 variable's size field is 32 bits and MATLAB reads v5/v7 variables up to 2 GiB.
// Uncompressed: matio's zlib (MATLAB's -v7) made the paper run's log 5.53 MB instead of 7.45
// MB for 0.27 s of CPU instead of 0.03 s (the whole run without a log: 0.12 s); h5 is the
// compressed binary log (4.91 MB, 0.12 s).
constexpr uint64_t kMaxVariableBytes = uint64_t{1} << 31;

struct VarFree {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarFree>;

bool IsIdentifier(const std::string& s) {
  if (s.empty() || s.size() > 63 || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

class MatSink final : public sim::LogSink {
 public:
  ~MatSink() override { DropRows(); }

  void Open(const std::string& path, const std::vector<SinkColumn>& columns,
            const LogAttributes& attributes) override {
    DropRows();
    path_ = path;
    columns_ = columns;
    attributes_ = attributes;
    for (const auto& c : columns) {
      if (!IsIdentifier(c.name)) Fail("column '" + c.name + "' is not a MATLAB field name");
    }
    for (const auto& [name, value] : attributes.gains) {
      if (!IsIdentifier(name)) Fail("gain '" + name + "' is not a MATLAB field name");
    }
    // Create the file now, so that a path that cannot be written fails before the run's rows.
    mat_t* mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
    if (!mat) Fail("cannot create the file");
    Mat_Close(mat);
    rows_path_ = path + ".rows.tmp";
    rows_file_ = std::fopen(rows_path_.c_str(), "w+b");
    if (!rows_file_) Fail("cannot create the temporary file " + rows_path_);
    block_.assign(kBlockRows * columns.size(), 0.0);
    in_block_ = 0;
    rows_ = 0;
    block_sizes_.clear();
  }

  void AppendRows(const double* rows, size_t count) override {
    const size_t n = columns_.size();
    for (size_t i = 0; i < count; ++i) {
      for (size_t c = 0; c < n; ++c) block_[c * kBlockRows + in_block_] = rows[i * n + c];
      ++rows_;
      if (++in_block_ == kBlockRows) WriteBlock();
    }
  }

  void AddText(const std::string& name, const std::string& value) override {
    attributes_.text.emplace_back(name, value);
  }

  void Close() override {
    WriteBlock();
    const uint64_t rows = rows_;
    if (rows * columns_.size() * sizeof(double) >= kMaxVariableBytes) {
      DropRows();
      Fail("the log (" + std::to_string(rows) + " rows of " + std::to_string(columns_.size()) +
           " columns) is larger than a MAT v5 variable holds (2 GiB); use --log-format h5");
    }
    WriteAttributes();
    std::FILE* out = std::fopen(path_.c_str(), "ab");
    if (!out) Fail("cannot append to the file");
    std::vector<std::string> names;
    for (const auto& c : columns_) names.push_back(c.name);
    const bool ok = WriteLogStruct(out, "log", names, rows,
                                   [&](size_t c, std::FILE* f) { return CopyColumn(c, f); });
    const bool closed = std::fclose(out) == 0;
    DropRows();
    if (!ok || !closed) Fail("cannot write the file");
  }

 private:
  // Rows per block of the temporary file: 2048 rows of the 129-column log are 2 MiB.
  static constexpr size_t kBlockRows = 2048;

  void WriteBlock() {
    if (in_block_ == 0 || !rows_file_) return;
    const size_t n = columns_.size();
    bool ok = true;
    for (size_t c = 0; c < n && ok; ++c) {
      ok = std::fwrite(block_.data() + c * kBlockRows, sizeof(double), in_block_, rows_file_) ==
           in_block_;
    }
    block_sizes_.push_back(in_block_);
    in_block_ = 0;
    if (!ok) Fail("cannot write the temporary file " + rows_path_);
  }

  // Column c of every block, in order, to `out`.
  bool CopyColumn(size_t c, std::FILE* out) {
    if (std::fflush(rows_file_) != 0) return false;
    const int fd = fileno(rows_file_);
    std::vector<double>& buf = copy_;
    long long offset = 0;
    for (size_t rows : block_sizes_) {
      buf.resize(rows);
      const size_t bytes = rows * sizeof(double);
      const long long at = offset + static_cast<long long>(c * bytes);
      if (pread(fd, buf.data(), bytes, at) != static_cast<ssize_t>(bytes)) return false;
      if (std::fwrite(buf.data(), 1, bytes, out) != bytes) return false;
      offset += static_cast<long long>(bytes * columns_.size());
    }
    return true;
  }

  void DropRows() {
    if (rows_file_) std::fclose(rows_file_);
    rows_file_ = nullptr;
    if (!rows_path_.empty()) std::remove(rows_path_.c_str());
    rows_path_.clear();
  }

  // units, info and gains (matio), in a new file; the struct log is appended after them.
  void WriteAttributes() {
    std::vector<std::string> names, units;
    for (const auto& c : columns_) {
      names.push_back(c.name);
      units.push_back(c.unit);
    }
    Var unit = Struct("units", names);
    for (size_t c = 0; c < columns_.size(); ++c) Set(unit.get(), names[c], Text(units[c]));
    std::vector<std::string> info_names, gain_names;
    for (const auto& [name, value] : attributes_.text) info_names.push_back(name);
    Var info = Struct("info", info_names);
    for (size_t i = 0; i < info_names.size(); ++i) {
      Set(info.get(), info_names[i], Text(attributes_.text[i].second));
    }
    for (const auto& [name, value] : attributes_.gains) gain_names.push_back(name);
    Var gains = Struct("gains", gain_names);
    std::vector<double> gain_values;
    for (const auto& [name, value] : attributes_.gains) gain_values.push_back(value);
    for (size_t i = 0; i < gain_names.size(); ++i) {
      size_t dims[2] = {1, 1};
      Set(gains.get(), gain_names[i],
          Mat_VarCreate(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &gain_values[i],
                        MAT_F_DONT_COPY_DATA));
    }
    mat_t* mat = Mat_CreateVer(path_.c_str(), nullptr, MAT_FT_MAT5);
    if (!mat) Fail("cannot create the file");
    bool ok = true;
    for (matvar_t* v : {unit.get(), info.get(), gains.get()}) {
      ok = ok && Mat_VarWrite(mat, v, MAT_COMPRESSION_NONE) == 0;
    }
    if (Mat_Close(mat) != 0 || !ok) Fail("cannot write the file");
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": MAT: " + what);
  }

  Var Struct(const char* name, const std::vector<std::string>& fields) {
    std::vector<const char*> f;
    for (const auto& s : fields) f.push_back(s.c_str());
    f.push_back(nullptr);
    const size_t dims[2] = {1, 1};
    Var v(Mat_VarCreateStruct2(name, 2, dims, f.data()));
    if (!v) Fail(std::string("cannot create the struct ") + name);
    return v;
  }

  void Set(matvar_t* st, const std::string& field, matvar_t* value) {
    if (!value) Fail("cannot create the field " + field);
    Mat_VarSetStructFieldByName(st, field.c_str(), 0, value);
  }

  // A 1 x n char array; ASCII (other bytes become '?': a v5 char array holds characters, not
  // UTF-8 bytes, and the project's scenario files are ASCII).
  matvar_t* Text(const std::string& s) {
    texts_.emplace_back(s);
    std::string& t = texts_.back();
    for (char& c : t) {
      if (static_cast<unsigned char>(c) >= 0x80) c = '?';
    }
    size_t dims[2] = {t.empty() ? size_t{0} : size_t{1}, t.size()};
    return Mat_VarCreate(nullptr, MAT_C_CHAR, MAT_T_UINT8, 2, dims, t.data(), MAT_F_DONT_COPY_DATA);
  }

  std::string path_, rows_path_;
  std::vector<SinkColumn> columns_;
  LogAttributes attributes_;
  std::FILE* rows_file_ = nullptr;
  std::vector<double> block_, copy_;  // one block, column-major; one column of one block
  std::vector<size_t> block_sizes_;   // rows per block written
  size_t in_block_ = 0;
  uint64_t rows_ = 0;
  std::deque<std::string> texts_;  // the char arrays' bytes (matio keeps the pointers)
};

}  // namespace

std::unique_ptr<sim::LogSink> MakeMatSink() { return std::make_unique<MatSink>(); }

}  // namespace armlab::log_formats
