// Runs the points of a study (armlab sweep, armlab tune, a Slurm array task): each point an
// `armlab run` command line, run in long-lived forked workers (study_workers.h), a fixed number
// at once, with progress on stderr: a status line redrawn in place on a terminal, one plain
// line per point otherwise.
#pragma once

#include <atomic>
#include <chrono>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/lab/reference.h"
#include "app/lab/study.h"
#include "app/study_workers.h"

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
// *stop (when given) is checked at every IK sample: sim::Interrupted within one sample of it.
std::vector<std::string> PrepareSharedReferences(const std::string& scenario,
                                                 const std::vector<sim::StudyPoint>& points,
                                                 const std::string& dir, size_t min_points = 2,
                                                 const std::atomic<bool>* stop = nullptr);

// The shared references this process holds for its study, by file: those PrepareSharedReferences
// built and wrote, and those PreloadSharedReferences read. A worker forked from the study
// (study_workers.h) so takes the reference that `armlab run --reference FILE` names from memory,
// the same numbers as the file's, instead of reading and checking the file once per point.
// nullptr when FILE is not one of them or holds another key (the run then reads the file).
std::shared_ptr<const sim::Reference> StudyReference(const std::string& file,
                                                     const std::string& key);
// Reads the reference files of the given points (files: per point, as PrepareSharedReferences
// returned them) into StudyReference, each file once (a Slurm array task before its workers
// fork). A file that cannot be read is left to the point's run, which reports it.
void PreloadSharedReferences(const std::string& scenario,
                             const std::vector<sim::StudyPoint>& points,
                             const std::vector<std::string>& files,
                             const std::vector<size_t>& which);

// Runs the jobs in `parallel` workers (<= 0: every core) forked for them (WorkerPool::Run: a
// crashed worker's job fails alone, with code 128 + its signal). on_done(i, exit_code) is
// called in the parent as each ends. SIGINT / SIGTERM (CatchStopSignals, installed here too, as
// early as possible by the caller): the points are stopped and RunFailure is thrown ("interrupted
// by SIGINT;
// ..."; the caller says what is kept and how to go on).
void RunJobs(const std::vector<Job>& jobs, int parallel,
             const std::function<void(size_t, int)>& on_done);

int DefaultParallel();

}  // namespace armlab::app
