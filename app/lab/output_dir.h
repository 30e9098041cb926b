// The --out folder of a headless run, written atomically: a lock (DIR/.armlab.lock, flock) so
// that a second run into the same folder fails at once, the files written into a temporary
// folder inside DIR and renamed into place at the end (metrics.json last), outputs of an
// earlier run that this run did not write removed. A run that stops half way leaves DIR as
// it was. Checked before any work: DIR can be created and written.
#pragma once

#include <string>
#include <vector>

#include "engine/model/model.h"

namespace armlab::sim {

// DIR cannot be used (not writable, not a folder, another run holds the lock): bad input,
// `armlab` exits 2. Write errors later on (ENOSPC, EIO) are std::runtime_error (exit 1).
class OutputError : public ModelError {
 public:
  using ModelError::ModelError;
};

class OutputDir {
 public:
  explicit OutputDir(const std::string& dir);
  ~OutputDir();  // removes the temporary folder unless committed; releases the lock
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::string& dir() const { return dir_; }
  // Where to write now (the temporary folder).
  const std::string& staging() const { return tmp_; }
  // Renames every file and folder of the temporary folder into DIR (`last` after the others;
  // a folder replaces the one of the same name), removes the names of `known` (files or
  // folders) that this run did not write, then the temporary folder. Returns the final paths,
  // in the order written.
  std::vector<std::string> Commit(const std::vector<std::string>& known,
                                  const std::string& last = "metrics.json");

 private:
  std::string dir_, tmp_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

// One output file (armlab ik --out, --write-targets), the same contract for a single file:
// written to a temporary file beside it (.NAME.armlab-tmp, locked with flock, so that a second
// command writing the same file fails at once) and renamed over NAME at Commit; a command that
// stops half way leaves NAME as it was. A path that exists and is not a regular file
// (/dev/full, /dev/stdout, a FIFO) is written in place: nothing is renamed over a device.
// Checked before any work: the folder exists and takes the file (OutputError, exit 2).
class OutputFile {
 public:
  explicit OutputFile(const std::string& path, const std::string& option = "--out");
  ~OutputFile();  // removes the temporary file unless committed
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  const std::string& path() const { return path_; }
  const std::string& staging() const { return tmp_; }  // where to write now
  void Commit();

 private:
  std::string path_, tmp_;
  int lock_fd_ = -1;
  bool committed_ = false;
};

// Writes `text` to path, checking every step (open, write, flush, close): throws
// std::runtime_error naming the file and the system error (ENOSPC, EIO, ...).
void WriteTextFile(const std::string& path, const std::string& text);

}  // namespace armlab::sim
