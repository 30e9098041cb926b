// `armlab sweep`: studies of many runs. A grid (several --param: their cartesian product) times
// N random draws (--sample NAME=DIST --samples N --seed S); every point an independent,
// deterministic `armlab run` (see app/lab/study.h), run in long-lived forked workers
// (app/study_workers.h: no exec per point, a crashed point fails alone) on every core
// (--backend local) or as a Slurm job array (--backend slurm, then --collect). DIR/study.json
// defines the study, DIR/jobs.txt lists every point's command, DIR/point_NNNN/metrics.json are the
// results, and DIR/points.csv, summary.md and the plots merge them. docs/headless.md and
// docs/cluster.md.
#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <thread>

#include "app/command.h"
#include "app/lab/reference.h"
#include "app/lab/scenario.h"
#include "app/lab/study.h"
#include "app/stop_signal.h"
#include "app/study_runner.h"
#include "engine/model/input_file.h"

namespace armlab::app {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

constexpr size_t kHardCap = 10'000'000;  // points of one study, even with --yes

struct SweepOptions {
  std::string scenario, out, gains_file;
  std::vector<std::string> params, samples, sets, sbatch_args;
  long n_samples = 0;
  uint64_t seed = 1;
  int jobs = 0;
  size_t max_points = 5000;
  bool yes = false, csv = false, plots = false, dry_run = false, resume = false, wait = false;
  std::string backend = "local";
  std::string partition, time_limit;
  int array_limit = 0, tasks = 0, cpus_per_task = 1;
  std::string collect, run_slice;
  int slice = -1;
};

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

void WriteText(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp);
    f << text;
    if (!f) throw std::runtime_error("cannot write " + tmp);
  }
  fs::rename(tmp, path);
}

// The last non-empty line of a point's log (why its run failed), cut to 300 characters.
std::string LastLine(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") != std::string::npos) last = line;
  }
  return last.size() > 300 ? last.substr(0, 300) + "..." : last;
}

// Fields that go into sweep.sbatch as #SBATCH lines: a control character (a newline) would
// start a shell line of its own there.
void CheckSbatchField(const std::string& option, const std::string& value) {
  for (const char c : value) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", u);
      throw InputError(option + ": control character " + hex + " in '" +
                       value.substr(0, std::min<size_t>(value.find(c), 60)) +
                       "...': the value goes into the batch script's #SBATCH lines");
    }
  }
}

// A study folder: its definition (study.json) and how its points run.
struct Study {
  std::string dir;
  sim::StudySpec spec;
  std::vector<sim::StudyPoint> points;
  std::string exe;
  bool csv = false, plots = false;
  int slices = 1;
  std::vector<std::string> references;  // per point: a shared reference file, or ""
  std::string interrupted;              // why the sweep stopped early (a signal), or ""
  json ToJson() const {
    json j = {{"armlab_study", 1},
              {"spec", spec.ToJson()},
              {"points", points.size()},
              {"exe", exe},
              {"csv", csv},
              {"plots", plots},
              {"slices", slices},
              {"references", references}};
    if (!interrupted.empty()) {  // read by people; --resume rewrites the file without it
      j["status"] = "interrupted";
      j["message"] = interrupted;
    }
    return j;
  }
  std::string MetricsPath(const sim::StudyPoint& p) const {
    return dir + "/" + p.dir + "/metrics.json";
  }
  std::vector<std::string> Command(const sim::StudyPoint& p) const {
    const std::string& ref = p.index < references.size() ? references[p.index] : "";
    return PointCommand(exe, spec.scenario, dir, p, csv, plots, ref);
  }
};

Study ReadStudy(const std::string& dir) {
  const std::string path = dir + "/study.json";
  std::optional<std::string> text = ReadInputFileIfExists(path, kStudyFile);
  if (!text) throw InputError(path + ": cannot open (is " + dir + " a study folder?)");
  Study s;
  s.dir = fs::absolute(dir).string();
  try {
    const json j = json::parse(*text);
    s.spec = sim::StudySpec::FromJson(j.at("spec"), path);
    s.exe = j.at("exe").get<std::string>();
    s.csv = j.at("csv").get<bool>();
    s.plots = j.at("plots").get<bool>();
    s.slices = j.at("slices").get<int>();
    s.points = sim::MakePoints(s.spec);
    if (j.contains("references")) s.references = j.at("references").get<std::vector<std::string>>();
    if (s.points.size() != j.at("points").get<size_t>() || s.slices < 1 ||
        (!s.references.empty() && s.references.size() != s.points.size())) {
      throw InputError(path + ": inconsistent study definition");
    }
  } catch (const json::exception& e) {
    throw InputError(path + ": not a study definition (" + e.what() + ")");
  }
  return s;
}

// Gathers every point's metrics.json, writes the merged outputs; exit 1 when a point has no
// complete result (malformed files are named).
int Collect(const Study& s, bool quiet = false) {
  std::vector<sim::PointResult> results;
  std::vector<std::string> malformed;
  size_t missing = 0, failed = 0;  // failed: its run ended without a result (its log says why)
  std::string first_failed;
  for (const auto& p : s.points) {
    results.push_back(sim::ReadPointResult(s.MetricsPath(p)));
    if (results.back().state == sim::PointResult::State::kMalformed) {
      malformed.push_back(s.MetricsPath(p) + " (" + results.back().error + ")");
    } else if (results.back().state == sim::PointResult::State::kMissing) {
      ++missing;
      // Not run, or interrupted (metrics.json says so): --resume finishes it. A run that
      // exited on its own without a result (bad input, a crash) would fail the same again.
      const std::string log = s.dir + "/logs/" + p.dir + ".log";
      if (results.back().error != "interrupted" && fs::exists(log) &&
          !fs::exists(s.MetricsPath(p))) {
        ++failed;
        if (first_failed.empty()) first_failed = p.dir + ": " + LastLine(log);
      }
    }
  }
  const auto files = sim::WriteStudyOutputs(s.spec, s.points, results, s.dir);
  size_t diverged = 0;
  for (const auto& r : results) {
    if (r.state == sim::PointResult::State::kDone && r.status != "finished") ++diverged;
  }
  if (!quiet) {
    std::cout << "sweep: " << s.points.size() << " points (" << diverged << " diverged";
    if (missing + malformed.size() > 0) {
      std::cout << ", " << missing + malformed.size() << " without a complete result";
    }
    std::cout << "); wrote " << s.dir << "/";
    for (size_t i = 0; i < files.size(); ++i) std::cout << (i ? ", " : "") << files[i];
    std::cout << "\n";
  }
  for (size_t i = 0; i < malformed.size() && i < 10; ++i) {
    std::cerr << "armlab: malformed metrics.json: " << malformed[i] << "\n";
  }
  if (!malformed.empty()) {
    throw RunFailure(std::to_string(malformed.size()) + " point(s) with a malformed metrics.json" +
                     ", first " + malformed[0] +
                     (missing ? "; " + std::to_string(missing) + " point(s) not run" : ""));
  }
  if (failed > 0) {
    throw RunFailure(std::to_string(failed) + " of " + std::to_string(s.points.size()) +
                     " point(s) failed without a result (first: " + first_failed + "; see " +
                     s.dir + "/logs)" +
                     (missing > failed ? "; " + std::to_string(missing - failed) +
                                             " not run or interrupted (--resume runs those)"
                                       : ""));
  }
  if (missing > 0) {
    throw RunFailure(std::to_string(missing) + " of " + std::to_string(s.points.size()) +
                     " point(s) have no complete result (not run or interrupted; see " + s.dir +
                     "/logs; rerun with --resume)");
  }
  return 0;
}

// Runs the given points (indices into s.points) that are not complete yet.
void RunPoints(const Study& s, const std::vector<size_t>& which, int parallel,
               const std::string& what) {
  std::vector<size_t> todo;
  for (size_t i : which) {
    if (sim::ReadPointResult(s.MetricsPath(s.points[i])).state != sim::PointResult::State::kDone) {
      todo.push_back(i);
    }
  }
  fs::create_directories(s.dir + "/logs");
  std::vector<Job> jobs;
  for (size_t i : todo) {
    const auto& p = s.points[i];
    fs::remove_all(s.dir + "/" + p.dir);  // a half-written point is redone from scratch
    jobs.push_back({s.Command(p), s.dir + "/logs/" + p.dir + ".log"});
  }
  Progress progress(what, todo.size(), which.size() - todo.size());
  RunJobs(jobs, parallel, [&](size_t k, int code) {
    const auto& p = s.points[todo[k]];
    const auto r = sim::ReadPointResult(s.MetricsPath(p));
    const bool ok = r.state == sim::PointResult::State::kDone && r.status == "finished";
    std::string note = r.state == sim::PointResult::State::kDone
                           ? (r.message.empty() ? "" : r.message)
                           : "exit " + std::to_string(code) + ", see logs/" + p.dir + ".log";
    progress.Done(p.dir, ok, note);
  });
  progress.Finish();
}

std::string RunCapture(const std::string& cmd, int* status) {
  std::string out;
  FILE* f = popen(cmd.c_str(), "r");
  if (!f) {
    *status = -1;
    return out;
  }
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, f)) out.append(buf, n);
  const int st = pclose(f);
  *status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}

// Waits for a Slurm job to leave the queue, showing the points as they complete.
void WaitForSlurm(const Study& s, const std::string& job) {
  std::vector<bool> done(s.points.size(), false);
  size_t already = 0;
  for (size_t i = 0; i < s.points.size(); ++i) {
    done[i] =
        sim::ReadPointResult(s.MetricsPath(s.points[i])).state == sim::PointResult::State::kDone;
    already += done[i];
  }
  Progress progress("sweep (slurm job " + job + ")", s.points.size() - already, already);
  bool queued = true;
  while (true) {
    for (size_t i = 0; i < s.points.size(); ++i) {
      if (done[i]) continue;
      const auto r = sim::ReadPointResult(s.MetricsPath(s.points[i]));
      if (r.state == sim::PointResult::State::kDone) {
        done[i] = true;
        progress.Done(s.points[i].dir, r.status == "finished", r.message);
      }
    }
    if (!queued) break;
    int status = 0;
    const std::string q = RunCapture("squeue -h -j " + job + " -o %i 2>/dev/null", &status);
    queued = status == 0 && q.find_first_not_of(" \n") != std::string::npos;
    if (queued) std::this_thread::sleep_for(std::chrono::seconds(2));
  }
  progress.Finish();
}

int SubmitSlurm(const Study& s, const SweepOptions& o) {
  std::ostringstream sh;
  sh << "#!/bin/bash\n# armlab sweep: one array task per slice of the points of study.json\n"
     << "#SBATCH --job-name=armlab-sweep\n"
     << "#SBATCH --array=0-" << s.slices - 1;
  if (o.array_limit > 0) sh << "%" << o.array_limit;
  sh << "\n#SBATCH --output=" << s.dir << "/logs/slurm_%A_%a.out\n"
     << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n";
  if (!o.partition.empty()) sh << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time_limit.empty()) sh << "#SBATCH --time=" << o.time_limit << "\n";
  for (const auto& a : o.sbatch_args) sh << "#SBATCH " << a << "\n";
  sh << "exec " << Quote(s.exe) << " sweep --run-slice " << Quote(s.dir)
     << " --slice \"$SLURM_ARRAY_TASK_ID\"\n";
  const std::string script = s.dir + "/sweep.sbatch";
  WriteText(script, sh.str());
  fs::permissions(script, fs::perms::owner_exec, fs::perm_options::add);
  fs::create_directories(s.dir + "/logs");
  int status = 0;
  const std::string out = RunCapture(
      "sbatch --parsable --chdir=" + Quote(s.dir) + " " + Quote(script) + " 2>&1", &status);
  if (status != 0) {
    throw RunFailure("sbatch failed (exit " + std::to_string(status) + "): " + out +
                     " (the batch script is " + script + ")");
  }
  const std::string job = out.substr(0, out.find_first_of(";\n"));
  WriteText(s.dir + "/slurm_job.txt", job + "\n");
  std::cout << "sweep: " << s.points.size() << " points in " << s.slices
            << " array task(s); submitted Slurm job " << job << " (" << script << ")\n";
  if (!o.wait) {
    std::cout << "when it has ended: armlab sweep --collect " << s.dir << "\n";
    return 0;
  }
  WaitForSlurm(s, job);
  return Collect(s);
}

sim::StudySpec BuildSpec(const SweepOptions& o) {
  sim::StudySpec spec;
  CheckInputFile(o.scenario, kScenarioFile);  // a regular file (not a FIFO: no wait on it)
  spec.scenario = fs::absolute(o.scenario).string();
  if (!o.gains_file.empty()) {
    spec.sets = sim::GainSetOverrides(sim::LoadGainSetFile(o.gains_file));
  }
  spec.sets.insert(spec.sets.end(), o.sets.begin(), o.sets.end());
  std::set<std::string> names;
  for (const auto& item : o.params) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw InputError("--param '" + item + "': expected NAME=V1,V2,...");
    }
    sim::StudyAxis a;
    a.name = item.substr(0, eq);
    std::stringstream ss(item.substr(eq + 1));
    for (std::string v; std::getline(ss, v, ',');) {
      if (v.empty()) throw InputError("--param '" + item + "': empty value");
      a.values.push_back(v);
    }
    if (item.back() == ',') throw InputError("--param '" + item + "': empty value");
    if (!names.insert(sim::StudyField(a.name)).second) {
      throw InputError("--param '" + item + "': " + a.name + " is given twice");
    }
    spec.axes.push_back(a);
  }
  for (const auto& item : o.samples) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw InputError("--sample '" + item + "': expected NAME=DIST (uniform:A:B, ...)");
    }
    sim::StudySample smp;
    smp.name = item.substr(0, eq);
    smp.dist = sim::ParseDistribution(item.substr(eq + 1), "--sample '" + item + "'");
    const bool dir_field = sim::StudyField(smp.name) == "disturbances.ee_force_step.direction";
    if (dir_field != (smp.dist.kind == sim::Distribution::Kind::kSphere)) {
      throw InputError("--sample '" + item + "': " +
                       (dir_field ? "the force direction takes the distribution 'sphere'"
                                  : "'sphere' is for force_direction only"));
    }
    if (!names.insert(sim::StudyField(smp.name)).second) {
      throw InputError("--sample '" + item + "': " + smp.name + " is given twice");
    }
    spec.samples.push_back(smp);
  }
  if (!spec.samples.empty() && o.n_samples <= 0) {
    throw InputError("--sample needs --samples N (N >= 1 draws)");
  }
  if (o.n_samples < 0) throw InputError("--samples: expected N >= 0");
  spec.n_samples = o.n_samples;
  spec.seed = o.seed;
  if (spec.axes.empty() && spec.n_samples == 0) {
    throw InputError("sweep: give at least one --param NAME=V1,V2,... or --sample with --samples");
  }
  return spec;
}

void WriteStudyJson(const Study& s) {
  WriteText(s.dir + "/study.json",
            s.ToJson().dump(2, ' ', false, json::error_handler_t::replace) + "\n");
}

// A signal while the shared references were built (before any point ran): what exists is
// written, marked interrupted (study.json with "status": "interrupted", points.csv and
// summary.md with every point not run), and --resume starts the study from there.
RunFailure InterruptedBeforePoints(Study& s, const std::string& where) {
  s.references.assign(s.points.size(), "");  // --resume builds them again
  s.interrupted = "interrupted by " + StopSignalName() + " " + where + "; no point ran";
  WriteStudyJson(s);
  try {
    Collect(s, true);
  } catch (const std::exception&) {  // every point "not run": the message below says so
  }
  return RunFailure("sweep: " + s.interrupted + "; wrote " + s.dir +
                    "/study.json, points.csv, summary.md (rerun with --resume)");
}

// --run-slice DIR: one Slurm array task, the points of slice --slice (or SLURM_ARRAY_TASK_ID).
int RunSlice(const SweepOptions& o) {
  Study s = ReadStudy(o.run_slice);
  // The points run with this armlab (the one the batch script names), never a program a
  // study.json names: the file is data.
  s.exe = SelfExe();
  int k = o.slice;
  if (k < 0) {
    const char* env = std::getenv("SLURM_ARRAY_TASK_ID");
    k = env ? std::atoi(env) : -1;
  }
  if (k < 0 || k >= s.slices) {
    throw InputError("--slice: expected 0.." + std::to_string(s.slices - 1) +
                     " (or SLURM_ARRAY_TASK_ID)");
  }
  const size_t n = s.points.size(), S = static_cast<size_t>(s.slices);
  std::vector<size_t> which;
  for (size_t i = n * static_cast<size_t>(k) / S; i < n * (static_cast<size_t>(k) + 1) / S; ++i) {
    which.push_back(i);
  }
  int parallel = o.jobs;
  if (parallel <= 0) {
    const char* cpus = std::getenv("SLURM_CPUS_PER_TASK");
    parallel = cpus ? std::max(1, std::atoi(cpus)) : 1;
  }
  // The slice's references read once here, before the workers fork (not once per point).
  PreloadSharedReferences(s.spec.scenario, s.points, s.references, which);
  RunPoints(s, which, parallel, "slice " + std::to_string(k));
  size_t incomplete = 0;
  for (size_t i : which) {
    incomplete +=
        sim::ReadPointResult(s.MetricsPath(s.points[i])).state != sim::PointResult::State::kDone;
  }
  if (incomplete > 0) throw RunFailure(std::to_string(incomplete) + " point(s) did not finish");
  return 0;
}

void CheckSweepOptions(const SweepOptions& o) {
  if (o.scenario.empty() || o.out.empty()) {
    throw InputError("sweep: --scenario and --out are needed (or --collect DIR)");
  }
  if (o.backend != "local" && o.backend != "slurm") {
    throw InputError("--backend: expected local or slurm");
  }
  CheckSbatchField("--partition", o.partition);
  CheckSbatchField("--time", o.time_limit);
  for (const auto& a : o.sbatch_args) CheckSbatchField("--sbatch-arg", a);
  if (o.backend == "slurm") CheckSbatchField("--out", fs::absolute(o.out).string());
}

// The study the flags define: its points validated (bad names or values: exit 2 before anything
// runs) and within --max-points.
Study NewStudy(const SweepOptions& o) {
  Study s;
  s.spec = BuildSpec(o);
  const size_t n = sim::StudySize(s.spec, kHardCap);
  if (n > o.max_points && !o.yes) {
    throw InputError("the study has " + std::to_string(n) + " points, more than --max-points " +
                     std::to_string(o.max_points) +
                     "; pass --yes to run it (or raise --max-points)");
  }
  s.points = sim::MakePoints(s.spec);
  sim::ValidatePoints(s.spec, s.points);
  s.exe = SelfExe();
  s.csv = o.csv;
  s.plots = o.plots;
  s.dir = fs::absolute(o.out).string();
  s.slices = static_cast<int>(std::min<size_t>(n, o.tasks > 0 ? o.tasks : 100));
  return s;
}

// The study's folder, locked for this sweep (held until exit); with --resume the study it holds
// must be this one (its slices are kept).
void OpenStudyFolder(Study& s, bool resume) {
  const std::string def = s.dir + "/study.json";
  if (fs::exists(s.dir) && !fs::is_directory(s.dir)) {
    throw InputError("--out " + s.dir + ": exists and is not a folder");
  }
  fs::create_directories(s.dir);
  const std::string lock = s.dir + "/.sweep.lock";
  const int fd = open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError("--out " + s.dir + ": cannot create " + lock);
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    throw InputError("--out " + s.dir + ": another armlab sweep is running in this folder");
  }
  if (!fs::exists(def)) return;
  if (!resume) {
    throw InputError(s.dir +
                     " already holds a study (study.json); --resume finishes it, or "
                     "choose another --out");
  }
  const Study old = ReadStudy(s.dir);
  if (old.spec.ToJson() != s.spec.ToJson()) {
    throw InputError(def +
                     ": --resume with a different study (other scenario, --param, "
                     "--sample, --samples, --seed, --set or --gains); choose another --out");
  }
  s.slices = old.slices;
}

// jobs.txt (one `armlab run` per line) and study.json.
void WriteStudyDefinition(const Study& s) {
  std::ostringstream jobs;
  for (const auto& p : s.points) {
    std::string line;
    for (const auto& a : s.Command(p)) line += (line.empty() ? "" : " ") + Quote(a);
    jobs << line << "\n";
  }
  WriteText(s.dir + "/jobs.txt", jobs.str());
  WriteStudyJson(s);
}

// Every point on this machine, then the tables; on a failure (or a signal) what exists so far.
int RunLocal(Study& s, const SweepOptions& o) {
  std::vector<size_t> all(s.points.size());
  for (size_t i = 0; i < all.size(); ++i) all[i] = i;
  const int parallel = o.jobs > 0 ? o.jobs : DefaultParallel();
  try {
    RunPoints(s, all, parallel, "sweep");
  } catch (const RunFailure& e) {
    if (StopRequested()) {  // study.json says so too (a failure's own message stays as it is)
      s.interrupted = e.what();
      WriteStudyJson(s);
    }
    try {
      Collect(s, true);  // what exists so far
    } catch (const std::exception&) {
    }
    throw RunFailure(std::string(e.what()) + "; finished points are kept (rerun with --resume)");
  }
  return Collect(s);
}

int Sweep(const SweepOptions& o) {
  if (!o.collect.empty()) return Collect(ReadStudy(o.collect));
  CatchStopSignals();  // from the start: a signal while loading or building is written as one
  if (!o.run_slice.empty()) return RunSlice(o);
  CheckSweepOptions(o);
  Study s = NewStudy(o);
  OpenStudyFolder(s, o.resume);
  // The points that share a trajectory share its reference: built once here, read by each
  // point's run (`armlab run --reference`; in memory in the workers), instead of once per point.
  try {
    s.references = PrepareSharedReferences(s.spec.scenario, s.points, s.dir, 2, StopFlag());
  } catch (const sim::Interrupted& e) {
    throw InterruptedBeforePoints(s, e.what());
  }
  WriteStudyDefinition(s);
  if (o.dry_run) {
    std::cout << "sweep: " << s.points.size() << " points; wrote " << s.dir
              << "/study.json and jobs.txt (one `armlab run` per line; then `armlab sweep "
                 "--collect "
              << s.dir << "`)\n";
    return 0;
  }
  if (o.backend == "slurm") return SubmitSlurm(s, o);
  return RunLocal(s, o);
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<SweepOptions>();
  auto* sub = root.add_subcommand(
      "sweep",
      "Studies of many runs: grids (--param) and Monte Carlo draws (--sample), each point an "
      "independent `armlab run`, on every core or a Slurm cluster");
  sub->add_option("--scenario", o->scenario, "scenario JSON file");
  std::string names;
  for (const auto& [alias, field] : sim::StudyAliases()) names += " " + alias + " (" + field + ")";
  sub->add_option("--param", o->params,
                  "NAME=V1,V2,... a grid axis; several --param: every combination. NAME: a "
                  "scenario field path as in --set (gains.lambda, model_uncertainty, ...) or a "
                  "short name:" +
                      names)
      ->take_all();
  sub->add_option("--sample", o->samples,
                  "NAME=DIST random field for --samples draws: uniform:A:B, normal:MU:SIGMA, "
                  "loguniform:A:B (0 < A), or sphere (force_direction)")
      ->take_all();
  sub->add_option("--samples", o->n_samples,
                  "draws per grid cell (each its own run seed from --seed and the draw index)")
      ->check(CLI::Range(0L, 10'000'000L));
  sub->add_option("--seed", o->seed, "study seed (default 1)")->check(WholeNumber(0, UINT64_MAX));
  sub->add_option("--set", o->sets, "fixed override for every point, key.path=value")->take_all();
  AddMaxWorkOption(sub, &o->sets);
  sub->add_option("--gains", o->gains_file,
                  "gain-set file (the GUI's Save gains / armlab tune): its controller and gains "
                  "for every point");
  sub->add_option("--jobs", o->jobs, "points run at once (default: all cores)")
      ->check(CLI::Range(1, 4096));
  sub->add_option("--out", o->out, "study folder");
  sub->add_option("--max-points", o->max_points,
                  "refuse larger studies without --yes (default 5000; 10 million at most)")
      ->check(WholeNumber(1, 10'000'000));
  sub->add_flag("--yes", o->yes, "run a study larger than --max-points");
  sub->add_flag("--resume", o->resume,
                "finish the study in --out: complete points are kept, the others (re)run");
  sub->add_flag("--csv", o->csv, "also write each point's log.csv");
  sub->add_flag("--plots", o->plots, "also write each point's SVG plots");
  sub->add_flag("--dry-run", o->dry_run,
                "write DIR/study.json and DIR/jobs.txt (one `armlab run` per point), run nothing");
  sub->add_option("--backend", o->backend,
                  "local (default: forked workers on every core) or slurm (sbatch job array)")
      ->check(CLI::IsMember({"local", "slurm"}));
  sub->add_option("--partition", o->partition, "slurm: partition");
  sub->add_option("--time", o->time_limit, "slurm: time limit per array task (e.g. 00:30:00)");
  sub->add_option("--array-limit", o->array_limit, "slurm: array tasks running at once (%N)")
      ->check(CLI::Range(1, 1'000'000));
  sub->add_option("--tasks", o->tasks, "slurm: array tasks (slices of the points; default 100)")
      ->check(CLI::Range(1, 1'000'000));
  sub->add_option("--cpus-per-task", o->cpus_per_task,
                  "slurm: cores per array task (its points run that many at once)")
      ->check(CLI::Range(1, 4096));
  sub->add_option("--sbatch-arg", o->sbatch_args,
                  "slurm: extra sbatch flag, e.g. --sbatch-arg=--mem=2G (repeatable)");
  sub->add_flag("--wait", o->wait, "slurm: wait for the job array, then collect");
  sub->add_option("--collect", o->collect,
                  "DIR: run nothing; merge the points' metrics.json of the study in DIR");
  sub->add_option("--run-slice", o->run_slice,
                  "DIR: run one slice of the study in DIR (what a Slurm array task does)");
  sub->add_option("--slice", o->slice, "slice index for --run-slice (default SLURM_ARRAY_TASK_ID)");
  sub->callback([o] { SetExitCode(Sweep(*o)); });
});

}  // namespace
}  // namespace armlab::app
