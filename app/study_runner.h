// Runs the points of a study (armlab sweep, armlab tune, a Slurm array task) as child
// `armlab run` processes, a fixed number at once, with progress on stderr: a status line
// redrawn in place on a terminal, one plain line per point otherwise.
#pragma once

#include <chrono>
#include <functional>
#include <string>
#include <vector>

#include "app/lab/study.h"

namespace armlab::app {

// "points done / total, failures, ETA" on stderr.
class Progress {
 public:
  // total: points to run now; skipped: already complete (resumed), shown in the count.
  Progress(std::string what, size_t total, size_t skipped = 0);
  void Done(const std::string& label, bool ok, const std::string& note = "");
  void Finish();  // ends the status line on a terminal
  size_t failures() const { return failures_; }

 private:
  void Draw(const std::string& line);
  std::string what_;
  size_t total_, skipped_, done_ = 0, failures_ = 0;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

// The child command of one point: `armlab run --scenario S --out OUT/DIR --quiet --no-csv
// --no-plots --set ...` (csv / plots keep those files; `--reference FILE` when reference is
// not empty: a reference built once for the points that share its trajectory).
std::vector<std::string> PointCommand(const std::string& exe, const std::string& scenario,
                                      const std::string& out_dir, const sim::StudyPoint& p,
                                      bool csv, bool plots, const std::string& reference = "");
// The reference files of the points that share a trajectory (sim::ReferenceKey): each
// reference of at least min_points points is built once here and written to dir/references/;
// returns, per point, its file's path, or "" for a point whose trajectory fewer share (its run
// builds its own) and for a reference that cannot be built (each of its points then fails on
// its own, as it would). armlab tune passes 1: each point runs once per evaluation.
std::vector<std::string> PrepareSharedReferences(const std::string& scenario,
                                                 const std::vector<sim::StudyPoint>& points,
                                                 const std::string& dir, size_t min_points = 2);

struct Job {
  std::vector<std::string> argv;
  std::string log;  // stdout and stderr of the child
};

// Runs the jobs, `parallel` at once (<= 0: every core). on_done(i, exit_code) is called in the
// parent as each ends. SIGINT / SIGTERM: the children are stopped and RunFailure is thrown
// ("interrupted by SIGINT; ..."; the caller says what is kept and how to go on).
void RunJobs(const std::vector<Job>& jobs, int parallel,
             const std::function<void(size_t, int)>& on_done);

int DefaultParallel();

}  // namespace armlab::app
