#include "app/study_runner.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <thread>

#include "app/command.h"
#include "app/lab/scenario.h"
#include "app/lab/session.h"
#include "app/stop_signal.h"

namespace armlab::app {
namespace {

namespace fs = std::filesystem;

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

using Remembered =
    std::map<std::string, std::pair<std::string, std::shared_ptr<const sim::Reference>>>;
Remembered& StudyReferences() {  // file -> (key, reference)
  static Remembered files;
  return files;
}

}  // namespace

std::shared_ptr<const sim::Reference> StudyReference(const std::string& file,
                                                     const std::string& key) {
  const auto it = StudyReferences().find(file);
  if (it == StudyReferences().end() || it->second.first != key) return nullptr;
  return it->second.second;
}

void PreloadSharedReferences(const std::string& scenario,
                             const std::vector<sim::StudyPoint>& points,
                             const std::vector<std::string>& files,
                             const std::vector<size_t>& which) {
  for (size_t i : which) {
    if (i >= files.size() || files[i].empty() || StudyReferences().count(files[i])) continue;
    try {
      const std::string key = sim::ReferenceKey(sim::LoadScenario(scenario, points[i].sets));
      if (auto ref = sim::ReadReferenceFile(files[i], key))
        StudyReferences()[files[i]] = {key, ref};
    } catch (const std::exception&) {  // the point's run reads the file and says what is wrong
    }
  }
}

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
                                                 const std::string& dir, size_t min_points,
                                                 const std::atomic<bool>* stop) {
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
      ref = sim::BuildSharedReference(group.first, stop);
    } catch (const ModelError&) {  // an unreachable path: each point reports it itself
      continue;
    }
    fs::create_directories(dir + "/references");
    const std::string path = dir + "/references/" + sim::ReferenceFileName(key);
    sim::WriteReferenceFile(path, *ref, key);
    StudyReferences()[path] = {key, ref};
    for (size_t i : which) files[i] = path;
  }
  return files;
}

int DefaultParallel() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

void RunJobs(const std::vector<Job>& jobs, int parallel,
             const std::function<void(size_t, int)>& on_done) {
  CatchStopSignals();
  WorkerPool pool(parallel);
  pool.Run(jobs, on_done);
}

}  // namespace armlab::app
