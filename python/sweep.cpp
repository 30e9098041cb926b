// armlab.sweep: `armlab sweep` itself (the study engine of app/cmd_sweep.cpp: one deterministic
// child `armlab run` per point on every core, references shared between the points of one
// trajectory, --resume), run as a child process; its points.csv returned as arrays.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "engine/model/input_file.h"
#include "python/bind.h"

extern char** environ;

namespace armlab::python {
namespace {

namespace fs = std::filesystem;

std::string ArmlabExe() {
  const char* env = std::getenv("ARMLAB_EXE");
  if (env && *env) return env;
  return ARMLAB_EXE;  // the build's armlab (python/CMakeLists.txt)
}

struct Child {
  pid_t pid = -1;
  int out = -1;  // its stdout and stderr
};

Child Spawn(const std::vector<std::string>& args) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("sweep: pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 1);
  posix_spawn_file_actions_adddup2(&fa, fds[1], 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  // Its own process group: a terminal's Ctrl+C reaches Python only, which then stops the sweep
  // (SIGINT: it stops its points and keeps what finished for resume=True).
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  Child c;
  const int err = posix_spawn(&c.pid, argv[0], &fa, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  close(fds[1]);
  if (err != 0) {
    close(fds[0]);
    throw std::runtime_error("sweep: cannot start " + args[0] + " (" + std::strerror(err) +
                             "); set ARMLAB_EXE to the armlab executable");
  }
  c.out = fds[0];
  return c;
}

// Reads the child's output until it exits; checks for Ctrl+C every 0.1 s (then SIGINT to the
// child, waits for it, and raises KeyboardInterrupt). Returns the exit code.
int Wait(Child c, std::string* output) {
  std::optional<py::error_already_set> pending;  // Ctrl+C: raised once the child has ended
  char buf[4096];
  while (true) {
    ssize_t n = 0;
    {
      py::gil_scoped_release release;
      pollfd p{c.out, POLLIN, 0};
      if (poll(&p, 1, 100) > 0)
        n = read(c.out, buf, sizeof buf);
      else
        n = -2;  // timeout
    }
    if (n > 0) output->append(buf, static_cast<size_t>(n));
    if (n == 0 || (n == -1 && errno != EINTR)) break;  // EOF
    if (!pending && PyErr_CheckSignals() != 0) {
      pending.emplace();
      kill(c.pid, SIGINT);
    }
  }
  close(c.out);
  int status = 0;
  {
    py::gil_scoped_release release;
    while (waitpid(c.pid, &status, 0) < 0 && errno == EINTR) {
    }
  }
  if (pending) throw *pending;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

std::string ArmlabMessages(const std::string& output) {
  std::istringstream in(output);
  std::string line, out;
  for (; std::getline(in, line);) {
    if (line.rfind("armlab: ", 0) == 0) out += (out.empty() ? "" : "\n") + line.substr(8);
  }
  return out.empty() ? output : out;
}

// points.csv (Python's csv module) as {column: array}: point and seed int64, the metrics and
// numeric axes float64 (nan where a point has no result), other columns str (JSON strings
// decoded: "smc_ndo", not "\"smc_ndo\"").
py::dict ReadPoints(const std::string& path) {
  const std::string text = ReadInputFile(path, kStudyFile);
  const py::list rows =
      py::module_::import("csv").attr("reader")(py::module_::import("io").attr("StringIO")(text));
  const py::module_ np = py::module_::import("numpy");
  py::dict out;
  if (rows.empty()) return out;
  const auto header = rows[0].cast<std::vector<std::string>>();
  std::vector<std::vector<std::string>> cells;
  for (size_t r = 1; r < rows.size(); ++r)
    cells.push_back(rows[r].cast<std::vector<std::string>>());
  for (size_t c = 0; c < header.size(); ++c) {
    const std::string& name = header[c];
    std::vector<double> numbers;
    bool numeric = name != "status";
    std::vector<std::string> texts;
    for (const auto& row : cells) {
      const std::string v = c < row.size() ? row[c] : "";
      texts.push_back(v);
      if (!numeric) continue;
      if (v.empty()) {
        numbers.push_back(std::nan(""));
        continue;
      }
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end != v.c_str() + v.size()) numeric = false;
      numbers.push_back(x);
    }
    if (numeric && (name == "point" || name == "seed")) {
      out[py::str(name)] = np.attr("array")(numbers).attr("astype")("int64");
    } else if (numeric) {
      out[py::str(name)] = np.attr("array")(numbers, py::arg("dtype") = "float64");
    } else {
      for (auto& t : texts) {
        if (nlohmann::json::accept(t)) {
          const auto j = nlohmann::json::parse(t);
          if (j.is_string()) t = j.get<std::string>();
        }
      }
      out[py::str(name)] = np.attr("array")(texts);
    }
  }
  return out;
}

py::dict Sweep(const Scenario& scenario, const py::object& params, const py::object& sample,
               long samples, long seed, const py::object& jobs, const py::object& controller,
               const py::object& gains, const py::object& set, const py::object& out, bool resume) {
  std::vector<std::string> args = {ArmlabExe(), "sweep", "--scenario",
                                   fs::absolute(scenario.path).string()};
  const py::object dumps = py::module_::import("json").attr("dumps");
  if (!params.is_none()) {
    for (const auto& [key, values] : params.cast<py::dict>()) {
      std::string item = py::str(key).cast<std::string>() + "=";
      bool first = true;
      for (const auto& v : values) {
        py::object x = py::reinterpret_borrow<py::object>(v);
        if (py::hasattr(x, "item") && py::hasattr(x, "dtype")) x = x.attr("item")();
        const std::string text = dumps(x).cast<std::string>();
        if (text.find(',') != std::string::npos) {
          throw py::value_error("sweep: params['" + py::str(key).cast<std::string>() +
                                "']: a value may not contain a comma (" + text + ")");
        }
        item += (first ? "" : ",") + text;
        first = false;
      }
      args.insert(args.end(), {"--param", item});
    }
  }
  if (!sample.is_none()) {
    for (const auto& [key, dist] : sample.cast<py::dict>()) {
      args.insert(args.end(), {"--sample", py::str(key).cast<std::string>() + "=" +
                                               py::str(dist).cast<std::string>()});
    }
  }
  if (samples > 0) args.insert(args.end(), {"--samples", std::to_string(samples)});
  args.insert(args.end(), {"--seed", std::to_string(seed)});
  if (!jobs.is_none()) args.insert(args.end(), {"--jobs", std::to_string(jobs.cast<int>())});
  for (const auto& s : RunSets(scenario, controller, gains, set)) {
    args.insert(args.end(), {"--set", s});
  }
  std::string dir;
  bool temporary = false;
  if (out.is_none()) {
    const char* tmp = std::getenv("TMPDIR");
    std::string pattern = std::string(tmp && *tmp ? tmp : "/tmp") + "/armlab_sweep_XXXXXX";
    if (!mkdtemp(pattern.data())) throw std::runtime_error("sweep: cannot create " + pattern);
    dir = pattern;
    temporary = true;
  } else {
    dir = fs::absolute(py::str(out).cast<std::string>()).string();
  }
  args.insert(args.end(), {"--out", dir});
  if (resume) args.push_back("--resume");
  std::string output;
  int code = 0;
  try {
    code = Wait(Spawn(args), &output);
  } catch (...) {
    if (temporary) fs::remove_all(dir);
    throw;
  }
  py::dict points;
  if (code == 0) points = ReadPoints(dir + "/points.csv");
  if (temporary) fs::remove_all(dir);
  if (code == 2) throw py::value_error(ArmlabMessages(output));
  if (code != 0) {
    throw std::runtime_error("armlab sweep exited " + std::to_string(code) + ": " +
                             ArmlabMessages(output));
  }
  return points;
}

}  // namespace

void BindSweep(py::module_& m) {
  m.def("sweep", &Sweep, py::arg("scenario"), py::arg("params") = py::none(),
        py::arg("sample") = py::none(), py::arg("samples") = 0, py::arg("seed") = 1,
        py::arg("jobs") = py::none(), py::arg("controller") = py::none(),
        py::arg("gains") = py::none(), py::arg("set") = py::none(), py::arg("out") = py::none(),
        py::arg("resume") = false,
        "A study, run by `armlab sweep` (the same engine: a child `armlab run` per point, "
        "references shared, resumable): params {name: [values]} is a grid (--param), sample "
        "{name: 'uniform:A:B' ...} with samples=N random draws (--sample, --samples), seed, "
        "jobs (default: every core), controller / gains / set fixed for every point. out: the "
        "study folder to keep (resume=True finishes an interrupted one); None: a temporary "
        "one, removed. Returns points.csv as {column: numpy array}. Bad input raises "
        "ValueError with armlab's message; Ctrl+C stops the points (KeyboardInterrupt).");
}

}  // namespace armlab::python
