#include "app/study_workers.h"

#include <dirent.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <stdexcept>
#include <thread>

#include "app/command.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

// A job on the wire: u32 argc, then each argument and the log path as u32 length + bytes. The
// reply: one i32, the command's exit code.
bool SendAll(int fd, const void* data, size_t size) {
  const char* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = send(fd, p, size, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

// false on EOF or an error; on EINTR it goes on unless a stop was requested (the worker stops).
bool RecvAll(int fd, void* data, size_t size) {
  char* p = static_cast<char*>(data);
  while (size > 0) {
    const ssize_t n = recv(fd, p, size, 0);
    if (n < 0 && errno == EINTR && !StopRequested()) continue;
    if (n <= 0) return false;
    p += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

void PutString(std::string& buf, const std::string& s) {
  const auto len = static_cast<std::uint32_t>(s.size());
  buf.append(reinterpret_cast<const char*>(&len), sizeof len);
  buf.append(s);
}

bool SendJob(int fd, const Job& job) {
  std::string buf;
  const auto argc = static_cast<std::uint32_t>(job.argv.size());
  buf.append(reinterpret_cast<const char*>(&argc), sizeof argc);
  for (const auto& a : job.argv) PutString(buf, a);
  PutString(buf, job.log);
  return SendAll(fd, buf.data(), buf.size());
}

bool RecvString(int fd, std::string& s) {
  std::uint32_t len = 0;
  if (!RecvAll(fd, &len, sizeof len) || len > (1u << 24)) return false;
  s.resize(len);
  return len == 0 || RecvAll(fd, s.data(), len);
}

bool RecvJob(int fd, Job& job) {
  std::uint32_t argc = 0;
  if (!RecvAll(fd, &argc, sizeof argc) || argc == 0 || argc > 100000) return false;
  job.argv.resize(argc);
  for (auto& a : job.argv) {
    if (!RecvString(fd, a)) return false;
  }
  return RecvString(fd, job.log);
}

void FlushAll() {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
}

// One job in the worker: its stdout and stderr into its log, the command line run in-process.
int RunJob(const Job& job, int out0, int err0) {
  const int log = open(job.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (log < 0) {
    const std::string msg = "armlab: cannot write " + job.log + ": " + std::strerror(errno) + "\n";
    if (write(err0, msg.data(), msg.size()) < 0) {
    }
    return 127;  // what posix_spawn's child gave for a log it could not open
  }
  FlushAll();
  dup2(log, STDOUT_FILENO);
  dup2(log, STDERR_FILENO);
  close(log);
  std::vector<char*> argv;
  for (const auto& a : job.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int code = 1;
  try {
    code = RunCommandLine(static_cast<int>(job.argv.size()), argv.data());
  } catch (...) {  // RunCommandLine catches std::exception; anything else fails this job only
    std::cerr << "armlab: error: unknown exception\n";
  }
  FlushAll();
  dup2(out0, STDOUT_FILENO);
  dup2(err0, STDERR_FILENO);
  return code;
}

// The worker: jobs until EOF (the study closed its socket), a stop, or the study's death. It
// never returns into the study's stack.
[[noreturn]] void WorkerMain(int fd, pid_t study) {
  prctl(PR_SET_PDEATHSIG, SIGTERM);
  if (getppid() != study) _exit(0);  // the study died before the line above
  CatchStopSignals();
  const int out0 = dup(STDOUT_FILENO), err0 = dup(STDERR_FILENO);
  while (!StopRequested()) {
    Job job;
    if (!RecvJob(fd, job)) break;
    std::int32_t code = RunJob(job, out0, err0);
    if (!SendAll(fd, &code, sizeof code)) break;
  }
  FlushAll();
  _exit(0);
}

size_t ThreadCount() {
  size_t n = 0;
  if (DIR* d = opendir("/proc/self/task")) {
    while (const dirent* e = readdir(d)) n += e->d_name[0] != '.';
    closedir(d);
  }
  return n;
}

std::string SignalText(int sig) {
  const char* name = strsignal(sig);
  return "signal " + std::to_string(sig) + (name ? std::string(" (") + name + ")" : "");
}

// The last line of a crashed job's log: why it has no result.
void NoteInLog(const std::string& log, int status) {
  std::string note = "armlab: the worker running this point ";
  if (WIFSIGNALED(status)) {
    note += "was killed by " + SignalText(WTERMSIG(status));
  } else {
    note += "exited with status " + std::to_string(WEXITSTATUS(status));
  }
  note += " before the point ended; the study's other points go on\n";
  if (FILE* f = std::fopen(log.c_str(), "a")) {
    std::fputs(note.c_str(), f);
    std::fclose(f);
  }
}

}  // namespace

WorkerPool::WorkerPool(int workers)
    : workers_(workers > 0 ? workers
                           : std::max(1, static_cast<int>(std::thread::hardware_concurrency()))) {}

WorkerPool::~WorkerPool() { StopAll(); }

void WorkerPool::Fork(Worker& w) {
  if (ThreadCount() > 1) {
    throw std::logic_error("study workers: fork from a process with " +
                           std::to_string(ThreadCount()) + " threads (fork before any thread)");
  }
  int sv[2];
  if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0) {
    throw RunFailure(std::string("study workers: socketpair: ") + std::strerror(errno));
  }
  FlushAll();
  const pid_t study = getpid();
  const pid_t pid = fork();
  if (pid < 0) {
    const int err = errno;
    close(sv[0]);
    close(sv[1]);
    throw RunFailure(std::string("study workers: fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    close(sv[0]);
    for (const Worker& other : pool_) {  // only its own socket: a worker's death is an EOF
      if (other.fd >= 0) close(other.fd);
    }
    WorkerMain(sv[1], study);
  }
  close(sv[1]);
  w = Worker{};
  w.pid = pid;
  w.fd = sv[0];
  ++forked_;
}

int WorkerPool::Reap(Worker& w) {
  if (w.fd >= 0) close(w.fd);
  int status = 0;
  while (w.pid > 0 && waitpid(w.pid, &status, 0) < 0 && errno == EINTR) {
  }
  w = Worker{};
  return status;
}

void WorkerPool::StopAll() {
  for (Worker& w : pool_) {
    if (w.pid > 0 && w.job >= 0) kill(w.pid, SIGTERM);  // a point under way: stop it
    if (w.fd >= 0) close(w.fd);                         // an idle worker: EOF, it exits
    w.fd = -1;
  }
  for (Worker& w : pool_) {
    if (w.pid > 0) Reap(w);
  }
  pool_.clear();
}

void WorkerPool::Run(const std::vector<Job>& jobs,
                     const std::function<void(size_t, int)>& on_done) {
  const std::atomic<bool>& stop = *StopFlag();
  if (pool_.size() < std::min(jobs.size(), static_cast<size_t>(workers_))) {
    pool_.resize(std::min(jobs.size(), static_cast<size_t>(workers_)));
  }
  size_t next = 0;
  bool forwarded = false;
  const auto finish = [&](Worker& w, int code) {
    const auto i = static_cast<size_t>(w.job);
    w.job = -1;
    if (!stop) on_done(i, code);
  };
  while (true) {
    for (Worker& w : pool_) {
      if (stop || next >= jobs.size()) break;
      if (w.job >= 0) continue;
      if (w.pid <= 0) Fork(w);
      if (!SendJob(w.fd, jobs[next])) {
        Reap(w);  // died while idle: the next round forks a replacement
        continue;
      }
      w.job = static_cast<long>(next++);
    }
    if (stop && !forwarded) {  // e.g. `kill -INT` of the study alone: its points stop too
      // The other signal: a worker that had the study's own signal too (sent to the group, as
      // Ctrl+C is) would die of a second one (SA_RESETHAND) before writing what it has.
      const int other = StopSignalName() == "SIGTERM" ? SIGINT : SIGTERM;
      for (const Worker& w : pool_) {
        if (w.pid > 0 && w.job >= 0) kill(w.pid, other);
      }
      forwarded = true;
    }
    std::vector<pollfd> fds;
    std::vector<Worker*> who;
    bool busy = false;
    for (Worker& w : pool_) {
      if (w.pid <= 0) continue;
      fds.push_back({w.fd, POLLIN, 0});
      who.push_back(&w);
      busy = busy || w.job >= 0;
    }
    if (!busy && (stop || next >= jobs.size())) break;
    // A bounded wait: a signal that lands just before poll() is seen within 0.1 s.
    if (poll(fds.data(), fds.size(), 100) <= 0) continue;
    for (size_t k = 0; k < fds.size(); ++k) {
      if (fds[k].revents == 0) continue;
      Worker& w = *who[k];
      std::int32_t code = 0;
      if (w.job >= 0 && recv(w.fd, &code, sizeof code, MSG_WAITALL) == sizeof code) {
        finish(w, code);
        continue;
      }
      // EOF: the worker died, during a point (a crash: that point fails alone) or idle.
      const long job = w.job;
      const int status = Reap(w);
      if (job >= 0) {
        NoteInLog(jobs[static_cast<size_t>(job)].log, status);
        w.job = job;
        finish(w, WIFSIGNALED(status) ? 128 + WTERMSIG(status) : WEXITSTATUS(status));
      }
    }
  }
  if (stop) {
    StopAll();
    // What to do next is the caller's to say (sweep: --resume; tune has no such option).
    throw RunFailure("interrupted by " + StopSignalName() + "; the runs under way were stopped");
  }
}

}  // namespace armlab::app
