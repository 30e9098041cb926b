#include "app/lab/output_dir.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>

namespace armlab::sim {
namespace fs = std::filesystem;

namespace {
std::string SysError(int err) { return std::strerror(err); }
}  // namespace

OutputDir::OutputDir(const std::string& dir) : dir_(dir) {
  std::error_code ec;
  if (dir.empty()) throw OutputError("--out: empty folder name");
  if (fs::exists(fs::status(dir, ec)) && !fs::is_directory(dir, ec))
    throw OutputError(dir + ": exists and is not a folder");
  fs::create_directories(dir, ec);
  if (ec) throw OutputError(dir + ": cannot create the output folder: " + ec.message());
  if (!fs::is_directory(dir, ec)) throw OutputError(dir + ": not a folder");
  const std::string lock = dir + "/.armlab.lock";
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw OutputError(dir + ": output folder not writable (" + SysError(errno) + ")");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    if (err == EWOULDBLOCK) {
      throw OutputError(dir + ": another armlab run is writing into this folder (lock " + lock +
                        " held); give another --out or wait for it");
    }
    throw OutputError(dir + ": cannot lock " + lock + ": " + SysError(err));
  }
  // We hold the lock: temporary folders left by a killed run are garbage.
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().filename().string().rfind(".armlab-tmp-", 0) == 0) fs::remove_all(e.path(), ec);
  }
  tmp_ = dir + "/.armlab-tmp-" + std::to_string(::getpid());
  fs::remove_all(tmp_, ec);
  if (!fs::create_directory(tmp_, ec) || ec) {
    const std::string why = ec ? ec.message() : "exists";
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw OutputError(dir + ": output folder not writable (" + why + ")");
  }
  // A probe file: a folder can allow mkdir and still refuse files (quota, read-only bind).
  WriteTextFile(tmp_ + "/.probe", "");
  fs::remove(tmp_ + "/.probe", ec);
}

OutputDir::~OutputDir() {
  std::error_code ec;
  if (!committed_ && !tmp_.empty()) fs::remove_all(tmp_, ec);
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

std::vector<std::string> OutputDir::Commit(const std::vector<std::string>& known,
                                           const std::string& last) {
  std::error_code ec;
  std::vector<std::string> names;
  bool has_last = false;
  for (const auto& e : fs::directory_iterator(tmp_)) {
    const std::string n = e.path().filename().string();
    if (n == last)
      has_last = true;
    else
      names.push_back(n);
  }
  std::sort(names.begin(), names.end());
  if (has_last) names.push_back(last);
  // Stale outputs first (so that the new metrics.json never sits beside an old log.csv).
  for (const auto& k : known) {
    if (std::find(names.begin(), names.end(), k) == names.end()) {
      fs::remove_all(dir_ + "/" + k, ec);
      if (ec) throw std::runtime_error(dir_ + "/" + k + ": cannot remove: " + ec.message());
    }
  }
  std::vector<std::string> out;
  for (const auto& n : names) {
    const std::string from = tmp_ + "/" + n, to = dir_ + "/" + n;
    if (fs::is_directory(from, ec) && fs::exists(fs::symlink_status(to, ec))) {
      fs::remove_all(to, ec);  // rename(2) does not replace a folder that holds files
      if (ec) throw std::runtime_error(to + ": cannot replace: " + ec.message());
    }
    if (std::rename(from.c_str(), to.c_str()) != 0)
      throw std::runtime_error(to + ": cannot move into place: " + SysError(errno));
    out.push_back(to);
  }
  fs::remove_all(tmp_, ec);
  committed_ = true;
  return out;
}

OutputFile::OutputFile(const std::string& path, const std::string& option) : path_(path) {
  if (path.empty()) throw OutputError(option + ": empty file name");
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (fs::is_directory(st)) throw OutputError(option + " " + path + ": is a folder, not a file");
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    tmp_ = path;  // a device or a FIFO: written in place
    return;
  }
  const fs::path p(path);
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent, ec)) {
    throw OutputError(option + " " + path + ": the folder " + parent.string() + " does not exist");
  }
  tmp_ = (parent / ("." + p.filename().string() + ".armlab-tmp")).string();
  lock_fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) {
    throw OutputError(option + " " + path + ": cannot write in " + parent.string() + " (" +
                      SysError(errno) + ")");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    ::close(lock_fd_);
    lock_fd_ = -1;
    const std::string tmp = tmp_;
    tmp_.clear();  // not ours: the destructor leaves it
    if (err == EWOULDBLOCK) {
      throw OutputError(option + " " + path + ": another armlab command is writing this file (" +
                        tmp + " locked); give another path or wait for it");
    }
    throw OutputError(option + " " + path + ": cannot lock " + tmp + ": " + SysError(err));
  }
  if (::ftruncate(lock_fd_, 0) != 0) {
    throw OutputError(option + " " + path + ": cannot write " + tmp_ + ": " + SysError(errno));
  }
}

OutputFile::~OutputFile() {
  if (!committed_ && lock_fd_ >= 0) ::unlink(tmp_.c_str());
  if (lock_fd_ >= 0) ::close(lock_fd_);
}

void OutputFile::Commit() {
  if (lock_fd_ >= 0 && std::rename(tmp_.c_str(), path_.c_str()) != 0)
    throw std::runtime_error(path_ + ": cannot move into place: " + SysError(errno));
  committed_ = true;
}

void WriteTextFile(const std::string& path, const std::string& text) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path + ": " + SysError(errno));
  const size_t n = text.empty() ? 0 : std::fwrite(text.data(), 1, text.size(), f);
  int err = n == text.size() ? 0 : errno;
  if (std::fflush(f) != 0 && !err) err = errno;
  if (std::ferror(f) && !err) err = EIO;
  if (std::fclose(f) != 0 && !err) err = errno;
  if (err) throw std::runtime_error("cannot write " + path + ": " + SysError(err));
}

}  // namespace armlab::sim
