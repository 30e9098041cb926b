// log.h5: one dataset per column group, extended chunk by chunk as rows arrive (see
// app/lab/log_sink.h for the layout).
#include <hdf5.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "app/log_formats/sinks.h"

namespace armlab::log_formats {
namespace {

using sim::LogAttributes;
using sim::SinkColumn;

// Rows per chunk: 4096 rows of a 6-joint group are 192 KiB, so the paper run's 8000 rows are
// two chunks per dataset (deflate works on whole chunks), and a streamed log is written every
// 4 s of simulated time at 1 kHz.
constexpr hsize_t kChunkRows = 4096;
// deflate level 1 with the shuffle filter: the paper run's log is 4.91 MB (the CSV 11.24 MB);
// level 4 saves 0.9 % more for ~20 % more time, level 9 1.1 % for ~60 %; without shuffle 5.78 MB.
constexpr unsigned kDeflateLevel = 1;

class H5Sink final : public sim::LogSink {
 public:
  ~H5Sink() override { CloseHandles(); }

  void Open(const std::string& path, const std::vector<SinkColumn>& columns,
            const LogAttributes& attributes) override {
    path_ = path;
    columns_ = columns.size();
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors are ours to report, naming the file
    file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
    if (file_ < 0) Fail("cannot create the file");
    for (const auto& [name, value] : attributes.text) TextAttribute(file_, name, value);
    const hid_t gains = H5Gcreate2(file_, "gains", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    if (gains < 0) Fail("cannot create the group gains");
    for (const auto& [name, value] : attributes.gains) NumberAttribute(gains, name, value);
    H5Gclose(gains);
    for (size_t c = 0; c < columns.size();) {
      Group g;
      g.first = c;
      while (c < columns.size() && columns[c].group == columns[g.first].group) ++c;
      g.width = c - g.first;
      CreateDataset(g, columns);
      groups_.push_back(std::move(g));
    }
  }

  void AppendRows(const double* rows, size_t count) override {
    for (size_t i = 0; i < count; ++i) {
      const double* row = rows + i * columns_;
      for (auto& g : groups_)
        g.buffer.insert(g.buffer.end(), row + g.first, row + g.first + g.width);
      if (++buffered_ == kChunkRows) Flush();
    }
  }

  void AddText(const std::string& name, const std::string& value) override {
    if (file_ >= 0) TextAttribute(file_, name, value);
  }

  void Close() override {
    Flush();
    if (CloseHandles() < 0) Fail("cannot close the file");
  }

 private:
  struct Group {
    std::string name;
    size_t first = 0, width = 0;
    hid_t dataset = -1;
    std::vector<double> buffer;  // buffered rows, row-major
  };

  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": HDF5: " + what);
  }

  void TextAttribute(hid_t where, const std::string& name, const std::string& value) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr = H5Acreate2(where, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    const char* text = value.c_str();
    const herr_t written = attr < 0 ? -1 : H5Awrite(attr, type, &text);
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    if (written < 0) Fail("cannot write the attribute " + name);
  }

  void TextListAttribute(hid_t where, const std::string& name,
                         const std::vector<std::string>& values) {
    const hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, H5T_VARIABLE);
    H5Tset_cset(type, H5T_CSET_UTF8);
    const hsize_t n = values.size();
    const hid_t space = H5Screate_simple(1, &n, nullptr);
    const hid_t attr = H5Acreate2(where, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
    std::vector<const char*> text;
    for (const auto& v : values) text.push_back(v.c_str());
    const herr_t written = attr < 0 ? -1 : H5Awrite(attr, type, text.data());
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
    if (written < 0) Fail("cannot write the attribute " + name);
  }

  void NumberAttribute(hid_t where, const std::string& name, double value) {
    const hid_t space = H5Screate(H5S_SCALAR);
    const hid_t attr =
        H5Acreate2(where, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t written = attr < 0 ? -1 : H5Awrite(attr, H5T_NATIVE_DOUBLE, &value);
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(space);
    if (written < 0) Fail("cannot write the attribute gains/" + name);
  }

  // rows x width (rows for a one-column group), empty and unlimited along the rows.
  void CreateDataset(Group& g, const std::vector<SinkColumn>& columns) {
    g.name = columns[g.first].group;
    const std::string& name = g.name;
    const int rank = g.width == 1 ? 1 : 2;
    const hsize_t dims[2] = {0, g.width}, max[2] = {H5S_UNLIMITED, g.width};
    const hsize_t chunk[2] = {kChunkRows, g.width};
    const hid_t space = H5Screate_simple(rank, dims, max);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, rank, chunk);
    H5Pset_shuffle(dcpl);
    H5Pset_deflate(dcpl, kDeflateLevel);
    g.dataset =
        H5Dcreate2(file_, name.c_str(), H5T_IEEE_F64LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
    if (g.dataset < 0) Fail("cannot create the dataset " + name);
    TextAttribute(g.dataset, "units", columns[g.first].unit);
    std::vector<std::string> names;
    for (size_t c = g.first; c < g.first + g.width; ++c) names.push_back(columns[c].name);
    TextListAttribute(g.dataset, "columns", names);
  }

  void Flush() {
    if (buffered_ == 0) return;
    for (auto& g : groups_) {
      const int rank = g.width == 1 ? 1 : 2;
      const hsize_t size[2] = {written_ + buffered_, g.width};
      const hsize_t start[2] = {written_, 0}, count[2] = {buffered_, g.width};
      bool ok = H5Dset_extent(g.dataset, size) >= 0;
      const hid_t file_space = ok ? H5Dget_space(g.dataset) : -1;
      ok = ok && file_space >= 0 &&
           H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr) >= 0;
      const hid_t mem_space = H5Screate_simple(rank, count, nullptr);
      ok = ok && H5Dwrite(g.dataset, H5T_NATIVE_DOUBLE, mem_space, file_space, H5P_DEFAULT,
                          g.buffer.data()) >= 0;
      H5Sclose(mem_space);
      if (file_space >= 0) H5Sclose(file_space);
      if (!ok) Fail("cannot write rows to the dataset " + g.name);
      g.buffer.clear();
    }
    written_ += buffered_;
    buffered_ = 0;
  }

  herr_t CloseHandles() {
    herr_t status = 0;
    for (auto& g : groups_) {
      if (g.dataset >= 0 && H5Dclose(g.dataset) < 0) status = -1;
      g.dataset = -1;
    }
    if (file_ >= 0 && H5Fclose(file_) < 0) status = -1;
    file_ = -1;
    return status;
  }

  std::string path_;
  size_t columns_ = 0;
  hid_t file_ = -1;
  std::vector<Group> groups_;
  hsize_t written_ = 0, buffered_ = 0;
};

}  // namespace

std::unique_ptr<sim::LogSink> MakeH5Sink() { return std::make_unique<H5Sink>(); }

}  // namespace armlab::log_formats
