#include "app/study_runner.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <thread>

#include "app/command.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"

extern char** environ;

namespace armlab::app {
namespace {

namespace fs = std::filesystem;

volatile sig_atomic_t g_stop = 0;
void OnSignal(int sig) { g_stop = sig; }

std::string Duration(double s) {
  char buf[32];
  if (!(s >= 0) || s > 1e7) return "?";
  if (s < 90) {
    std::snprintf(buf, sizeof buf, "%.0f s", s);
  } else if (s < 5400) {
    std::snprintf(buf, sizeof buf, "%.0f min %02.0f s", std::floor(s / 60), std::fmod(s, 60));
  } else {
    std::snprintf(buf, sizeof buf, "%.0f h %02.0f min", std::floor(s / 3600),
                  std::fmod(s / 60, 60));
  }
  return buf;
}

}  // namespace

Progress::Progress(std::string what, size_t total, size_t skipped)
    : what_(std::move(what)),
      total_(total),
      skipped_(skipped),
      tty_(isatty(STDERR_FILENO) == 1),
      start_(std::chrono::steady_clock::now()) {
  if (skipped_ > 0) {
    std::cerr << what_ << ": " << skipped_ << " point(s) already complete, " << total_
              << " to run\n";
  }
}

void Progress::Draw(const std::string& line) {
  if (tty_) {
    std::cerr << "\r\033[K" << line << std::flush;
  } else {
    std::cerr << line << "\n";
  }
}

void Progress::Done(const std::string& label, bool ok, const std::string& note) {
  ++done_;
  if (!ok) ++failures_;
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double eta = elapsed / static_cast<double>(done_) * static_cast<double>(total_ - done_);
  std::string line = what_ + ": " + std::to_string(done_ + skipped_) + "/" +
                     std::to_string(total_ + skipped_) + " done, " + std::to_string(failures_) +
                     " failed, " + Duration(elapsed) + " elapsed, ETA " +
                     (done_ == total_ ? "0 s" : Duration(eta));
  if (!tty_) line += "; " + label + (ok ? " ok" : " FAILED") + (note.empty() ? "" : ": " + note);
  Draw(line);
}

void Progress::Finish() {
  if (tty_ && done_ > 0) std::cerr << "\n";
}

std::vector<std::string> PointCommand(const std::string& exe, const std::string& scenario,
                                      const std::string& out_dir, const sim::StudyPoint& p,
                                      bool csv, bool plots, const std::string& reference) {
  std::vector<std::string> argv = {
      exe, "run", "--scenario", scenario, "--out", out_dir + "/" + p.dir, "--quiet"};
  if (!csv) argv.push_back("--no-csv");
  if (!plots) argv.push_back("--no-plots");
  if (!reference.empty()) {
    argv.push_back("--reference");
    argv.push_back(reference);
  }
  for (const auto& s : p.sets) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  return argv;
}

std::vector<std::string> PrepareSharedReferences(const std::string& scenario,
                                                 const std::vector<sim::StudyPoint>& points,
                                                 const std::string& dir, size_t min_points) {
  struct Group {
    sim::Scenario first;  // the scenario of the group's first point, to build from
    std::vector<size_t> points;
  };
  std::map<std::string, Group> by_key;  // ordered: the files in a fixed order
  for (size_t i = 0; i < points.size(); ++i) {
    sim::Scenario s = sim::LoadScenario(scenario, points[i].sets);
    Group& g = by_key[sim::ReferenceKey(s)];
    if (g.points.empty()) g.first = std::move(s);
    g.points.push_back(i);
  }
  std::vector<std::string> files(points.size());
  for (const auto& [key, group] : by_key) {
    const std::vector<size_t>& which = group.points;
    if (which.size() < min_points) continue;
    std::shared_ptr<const sim::Reference> ref;
    try {
      ref = sim::BuildSharedReference(group.first);
    } catch (const ModelError&) {  // an unreachable path: each point reports it itself
      continue;
    }
    fs::create_directories(dir + "/references");
    const std::string path = dir + "/references/" + sim::ReferenceFileName(key);
    sim::WriteReferenceFile(path, *ref, key);
    for (size_t i : which) files[i] = path;
  }
  return files;
}

int DefaultParallel() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

void RunJobs(const std::vector<Job>& jobs, int parallel,
             const std::function<void(size_t, int)>& on_done) {
  if (parallel <= 0) parallel = DefaultParallel();
  struct sigaction sa {
  }, old_int{}, old_term{};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  g_stop = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  std::map<pid_t, size_t> running;
  size_t next = 0;
  auto restore = [&] {
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
  };
  while (next < jobs.size() || !running.empty()) {
    while (!g_stop && next < jobs.size() && static_cast<int>(running.size()) < parallel) {
      const Job& j = jobs[next];
      std::vector<char*> argv;
      for (const auto& a : j.argv) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      posix_spawn_file_actions_t actions;
      posix_spawn_file_actions_init(&actions);
      posix_spawn_file_actions_addopen(&actions, 1, j.log.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                       0644);
      posix_spawn_file_actions_adddup2(&actions, 1, 2);
      pid_t pid = 0;
      const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
      posix_spawn_file_actions_destroy(&actions);
      if (rc != 0) {
        restore();
        throw std::runtime_error(std::string("cannot start ") + argv[0] + ": " + std::strerror(rc));
      }
      running[pid] = next++;
    }
    if (g_stop) {
      for (const auto& [pid, i] : running) kill(pid, SIGTERM);
    }
    if (running.empty()) break;
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      restore();
      throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const size_t i = it->second;
    running.erase(it);
    if (!g_stop) on_done(i, WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
  }
  restore();
  if (g_stop) {
    // What to do next is the caller's to say (sweep: --resume; tune has no such option).
    throw RunFailure(std::string("interrupted by ") + (g_stop == SIGINT ? "SIGINT" : "SIGTERM") +
                     "; the runs under way were stopped");
  }
}

}  // namespace armlab::app
