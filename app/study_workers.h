// Long-lived workers for the points of a study (armlab sweep, armlab tune, a Slurm array task):
// processes forked from the study, each running many points in turn, every point the same
// `armlab run` command line a child process would have run (study_runner.h PointCommand), run
// in-process through RunCommandLine. The study has loaded and checked every point and built the
// shared references before the first fork; a worker pays no exec, no library loading and no
// start-up per point.
//
// Why processes and not threads: a point that crashes (SIGSEGV, abort, the OOM killer) takes
// only its worker down; the pool reports that point failed (its log says by which signal) and
// forks a replacement, and the other points go on. A point's run keeps its own signal handling
// and stop flag (app/stop_signal.h) and its own stdout / stderr (the point's log), as a child
// process had.
//
// Forking is only safe from a single-threaded process: the pool refuses to fork when the
// process has another thread (std::logic_error). A worker stops after its current point on
// SIGINT / SIGTERM (the point writes what exists, marked interrupted), when the study closes
// its socket, and when the study dies (PR_SET_PDEATHSIG: SIGTERM).
#pragma once

#include <sys/types.h>

#include <functional>
#include <string>
#include <vector>

namespace armlab::app {

struct Job {
  std::vector<std::string> argv;  // an armlab command line (argv[0]: the program)
  std::string log;                // stdout and stderr of the job
};

class WorkerPool {
 public:
  // workers <= 0: one per core. Nothing is forked before the first Run.
  explicit WorkerPool(int workers);
  ~WorkerPool();  // closes the workers' sockets and waits for them
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  // Runs the jobs, at most `workers` at once, forking the workers it lacks. on_done(i, code) is
  // called in the study's process as each job ends: the command's exit code, or 128 + N when its
  // worker was killed by signal N (the job's log then ends with a line saying so). SIGINT /
  // SIGTERM (app/stop_signal.h; the caller installs CatchStopSignals): the workers stop their
  // points, no further job starts, and RunFailure is thrown ("interrupted by SIGINT; ...").
  void Run(const std::vector<Job>& jobs, const std::function<void(size_t, int)>& on_done);

  // Workers forked so far (replacements of crashed ones included).
  size_t forked() const { return forked_; }

 private:
  struct Worker {
    pid_t pid = -1;
    int fd = -1;    // the study's end of the worker's socket
    long job = -1;  // the job it runs, -1 when idle
  };
  void Fork(Worker& w);
  int Reap(Worker& w);  // waits for a dead worker (its wait status); the slot is free again
  void StopAll();
  int workers_;
  std::vector<Worker> pool_;
  size_t forked_ = 0;
};

}  // namespace armlab::app
