// The struct `log` of log.mat as one MAT v5 data element, appended after the variables matio
// wrote (a MAT v5 file is its 128-byte header and a sequence of elements), so that the columns
// are copied from the sink's temporary file one at a time instead of held in memory together
// (matio's Mat_VarWrite needs every field's data at once). The layout is MATLAB's "MAT-File
// Format" (miMATRIX of class mxSTRUCT_CLASS: array flags, dimensions, name, field name
// length, field names, then one miMATRIX of class mxDOUBLE_CLASS per field), in the machine's
// byte order, which is the order matio wrote the header with.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "app/log_formats/sinks.h"

namespace armlab::log_formats {
namespace {

constexpr uint32_t miINT8 = 1, miINT32 = 5, miUINT32 = 6, miDOUBLE = 9, miMATRIX = 14;
constexpr uint32_t mxSTRUCT_CLASS = 2, mxDOUBLE_CLASS = 6;

uint64_t Padded(uint64_t bytes) { return (bytes + 7) / 8 * 8; }

class Writer {
 public:
  explicit Writer(std::FILE* f) : f_(f) {}
  void U32(uint32_t v) { ok_ = ok_ && std::fwrite(&v, sizeof v, 1, f_) == 1; }
  void I32(int32_t v) { ok_ = ok_ && std::fwrite(&v, sizeof v, 1, f_) == 1; }
  void Tag(uint32_t type, uint64_t bytes) {
    U32(type);
    U32(static_cast<uint32_t>(bytes));
  }
  void Bytes(const void* data, size_t n) {
    ok_ = ok_ && (n == 0 || std::fwrite(data, 1, n, f_) == n);
  }
  void Pad(uint64_t bytes) {
    static const char zero[8] = {};
    Bytes(zero, static_cast<size_t>(Padded(bytes) - bytes));
  }
  // Array flags (class, no complex, no global, no logical) and the dimensions rows x cols.
  void Header(uint32_t cls, uint64_t rows, uint64_t cols) {
    Tag(miUINT32, 8);
    U32(cls);
    U32(0);
    Tag(miINT32, 8);
    I32(static_cast<int32_t>(rows));
    I32(static_cast<int32_t>(cols));
  }
  void Name(const std::string& name) {
    Tag(miINT8, name.size());
    Bytes(name.data(), name.size());
    Pad(name.size());
  }
  bool ok() const { return ok_; }
  std::FILE* file() const { return f_; }
  void Fail() { ok_ = false; }

 private:
  std::FILE* f_;
  bool ok_ = true;
};

}  // namespace

bool WriteLogStruct(std::FILE* out, const std::string& name, const std::vector<std::string>& fields,
                    uint64_t rows, const std::function<bool(size_t, std::FILE*)>& column) {
  size_t longest = 0;
  for (const auto& f : fields) longest = std::max(longest, f.size());
  const uint32_t name_length = static_cast<uint32_t>(longest + 1);  // with its NUL
  const uint64_t names_bytes = fields.size() * uint64_t{name_length};
  // One field: flags (16) + dimensions (16) + empty name (8) + the doubles' tag (8) + data.
  const uint64_t field_bytes = 48 + rows * 8;
  const uint64_t total = 16 + 16 + 8 + Padded(name.size()) + 8 + 8 + Padded(names_bytes) +
                         fields.size() * (8 + field_bytes);
  if (total >= (uint64_t{1} << 32)) return false;
  Writer w(out);
  w.Tag(miMATRIX, total);
  w.Header(mxSTRUCT_CLASS, 1, 1);
  w.Name(name);
  w.U32((4u << 16) | miINT32);  // field name length: a small data element
  w.I32(static_cast<int32_t>(name_length));
  w.Tag(miINT8, names_bytes);
  for (const auto& f : fields) {
    std::string padded = f;
    padded.resize(name_length, '\0');
    w.Bytes(padded.data(), padded.size());
  }
  w.Pad(names_bytes);
  for (size_t c = 0; c < fields.size() && w.ok(); ++c) {
    w.Tag(miMATRIX, field_bytes);
    w.Header(mxDOUBLE_CLASS, rows, 1);
    w.Name("");
    w.Tag(miDOUBLE, rows * 8);
    if (w.ok() && !column(c, w.file())) w.Fail();
  }
  return w.ok();
}

}  // namespace armlab::log_formats
