// `armlab sweep`: a parameter sweep (the paper's Figs. 8-10 and any other field). Every point
// is an independent, deterministic child process `armlab run --scenario FILE --set NAME=V ...
// --out DIR/point_NNN`, run in parallel on all cores; DIR/jobs.txt lists those commands one a
// line, so that a cluster scheduler can run one per job instead (see docs/headless.md).
#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "app/command.h"
#include "engine/sim/report.h"
#include "engine/sim/scenario.h"
#include "engine/sim/svg_plot.h"

extern char** environ;

namespace armlab::app {
namespace {

namespace fs = std::filesystem;

struct SweepOptions {
  std::string scenario, out;
  std::vector<std::string> params, sets;
  int jobs = 0;
  bool csv = false;
  bool dry_run = false;  // write jobs.txt only (a cluster runs the points)
  bool collect = false;  // run nothing; gather the points' metrics.json
};

struct Axis {
  std::string name;
  std::vector<std::string> values;
};

struct Point {
  std::vector<std::string> values;  // one per axis
  std::string dir;
  std::vector<std::string> argv;
  int exit_code = -1;
};

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string SelfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw std::runtime_error("cannot find the armlab executable (/proc/self/exe)");
  return p.string();
}

int Spawn(const Point& p) {
  std::vector<char*> argv;
  for (const auto& a : p.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  const std::string log = p.dir + "/run.log";
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error(std::string("cannot start armlab: ") + std::strerror(rc));
  return pid;
}

int Sweep(const SweepOptions& o) {
  std::vector<Axis> axes;
  for (const auto& item : o.params) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0 || eq + 1 == item.size()) {
      throw InputError("--param '" + item + "': expected NAME=V1,V2,...");
    }
    Axis a;
    a.name = item.substr(0, eq);
    std::stringstream ss(item.substr(eq + 1));
    for (std::string v; std::getline(ss, v, ',');) {
      if (v.empty()) throw InputError("--param '" + item + "': empty value");
      a.values.push_back(v);
    }
    axes.push_back(a);
  }
  if (axes.empty()) throw InputError("sweep: at least one --param NAME=V1,V2,... is needed");

  // The grid of points (the product of the axes), each checked before anything runs.
  std::vector<Point> points(1);
  for (const Axis& a : axes) {
    std::vector<Point> next;
    for (const Point& p : points) {
      for (const auto& v : a.values) {
        Point q = p;
        q.values.push_back(v);
        next.push_back(q);
      }
    }
    points = next;
  }
  const std::string exe = SelfExe();
  const std::string scenario = fs::absolute(o.scenario).string();
  fs::create_directories(o.out);
  std::ofstream jobs(o.out + "/jobs.txt");
  for (size_t i = 0; i < points.size(); ++i) {
    Point& p = points[i];
    char name[32];
    std::snprintf(name, sizeof name, "point_%03zu", i);
    p.dir = fs::absolute(fs::path(o.out) / name).string();
    std::vector<std::string> sets = o.sets;
    for (size_t a = 0; a < axes.size(); ++a) sets.push_back(axes[a].name + "=" + p.values[a]);
    sim::LoadScenario(o.scenario, sets);  // bad names or values: exit 2 before running anything
    p.argv = {exe, "run", "--scenario", scenario, "--out", p.dir, "--quiet"};
    if (!o.csv) p.argv.push_back("--no-csv");
    for (const auto& s : sets) {
      p.argv.push_back("--set");
      p.argv.push_back(s);
    }
    std::string line;
    for (const auto& a : p.argv) line += (line.empty() ? "" : " ") + Quote(a);
    jobs << line << "\n";
    fs::create_directories(p.dir);
  }
  jobs.close();

  if (o.dry_run) {
    std::cout << "sweep: " << points.size() << " points; wrote " << o.out
              << "/jobs.txt (run one line per job, then `armlab sweep ... --collect`)\n";
    return 0;
  }
  const int jobs_n =
      o.jobs > 0 ? o.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::map<pid_t, size_t> running;
  size_t next = 0;
  if (o.collect) next = points.size();
  for (Point& p : points) {
    if (o.collect) p.exit_code = fs::exists(p.dir + "/metrics.json") ? 0 : 2;
  }
  while (next < points.size() || !running.empty()) {
    while (next < points.size() && static_cast<int>(running.size()) < jobs_n) {
      running[Spawn(points[next])] = next;
      ++next;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      throw std::runtime_error("waitpid failed");
    }
    auto it = running.find(pid);
    if (it == running.end()) continue;
    points[it->second].exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
    running.erase(it);
  }

  // Gather.
  std::ofstream csv(o.out + "/sweep.csv");
  std::ofstream md(o.out + "/sweep.md");
  for (const auto& a : axes) csv << a.name << ",";
  csv << "exit_code,status,mse_x_m2,mse_y_m2,mse_z_m2,rms_x_m,rms_y_m,rms_z_m,max_error_m,"
         "peak_torque_Nm,chatter_Nm,dir\n";
  md << "| ";
  for (const auto& a : axes) md << a.name << " | ";
  md << "status | MSE x (m^2) | MSE y (m^2) | MSE z (m^2) | RMS x (m) | RMS y (m) | RMS z (m) | "
        "peak torque (N m) | chatter (N m/tick) |\n|";
  for (size_t i = 0; i < axes.size() + 9; ++i) md << "---|";
  md << "\n";
  csv.precision(10);
  int failures = 0;
  std::vector<double> xs, mse[3];
  bool numeric = axes.size() == 1;
  for (const Point& p : points) {
    nlohmann::json m;
    std::ifstream in(p.dir + "/metrics.json");
    if (in) {
      try {
        in >> m;
      } catch (const std::exception&) {
        m = nlohmann::json();
      }
    }
    if (p.exit_code == 2 || m.is_null()) {
      ++failures;
      std::cerr << "armlab: sweep point " << p.dir << " failed (exit " << p.exit_code << "), see "
                << p.dir << "/run.log\n";
    }
    auto num = [&](const char* k) { return m.contains(k) ? m[k].get<double>() : NAN; };
    std::string status = m.contains("status") ? m["status"].get<std::string>() : "failed";
    if (m.contains("message")) status = m["message"].get<std::string>();
    for (const auto& v : p.values) csv << v << ",";
    csv << p.exit_code << ",\"" << status << "\"," << num("mse_x") << "," << num("mse_y") << ","
        << num("mse_z") << "," << num("rms_x") << "," << num("rms_y") << "," << num("rms_z") << ","
        << num("max_error") << "," << num("peak_torque") << "," << num("chatter") << "," << p.dir
        << "\n";
    md << "| ";
    for (const auto& v : p.values) md << v << " | ";
    md << status << " | " << sim::Fmt(num("mse_x")) << " | " << sim::Fmt(num("mse_y")) << " | "
       << sim::Fmt(num("mse_z")) << " | " << sim::Fmt(num("rms_x")) << " | "
       << sim::Fmt(num("rms_y")) << " | " << sim::Fmt(num("rms_z")) << " | "
       << sim::Fmt(num("peak_torque")) << " | " << sim::Fmt(num("chatter")) << " |\n";
    if (numeric) {
      char* end = nullptr;
      const double x = std::strtod(p.values[0].c_str(), &end);
      numeric = end && *end == '\0';
      if (status == "finished") {
        xs.push_back(x);
        mse[0].push_back(num("mse_x"));
        mse[1].push_back(num("mse_y"));
        mse[2].push_back(num("mse_z"));
      }
    }
  }
  if (numeric && !xs.empty()) {
    sim::PlotPanel panel;
    panel.title = "Eq. 54 MSE per axis against " + axes[0].name + " (finished points)";
    panel.x_label = axes[0].name;
    panel.y_label = "MSE (m^2)";
    panel.log_y = true;
    const char* names[3] = {"mse_x", "mse_y", "mse_z"};
    for (int a = 0; a < 3; ++a) panel.series.push_back({names[a], xs, mse[a], false});
    sim::WriteSvg(o.out + "/sweep.svg", "Sweep of " + axes[0].name, {panel});
  }
  std::cout << "sweep: " << points.size() << " points, " << jobs_n << " in parallel; wrote "
            << o.out << "/sweep.csv, sweep.md" << (numeric && !xs.empty() ? ", sweep.svg" : "")
            << ", jobs.txt\n";
  if (failures > 0) throw RunFailure(std::to_string(failures) + " sweep point(s) failed to run");
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<SweepOptions>();
  auto* sub = root.add_subcommand(
      "sweep", "Sweep scenario fields; every point an independent `armlab run`, in parallel");
  sub->add_option("--scenario", o->scenario, "scenario JSON file")->required();
  sub->add_option("--param", o->params,
                  "NAME=V1,V2,... (a scenario field path as in --set; several --param: the grid "
                  "of all combinations)")
      ->required()
      ->take_all();
  sub->add_option("--set", o->sets, "fixed override for every point, key.path=value")->take_all();
  sub->add_option("--jobs", o->jobs, "points run at once (default: all cores)");
  sub->add_option("--out", o->out, "output directory")->required();
  sub->add_flag("--csv", o->csv, "also write each point's log.csv");
  sub->add_flag("--dry-run", o->dry_run,
                "write DIR/jobs.txt (one `armlab run` per point) and run nothing");
  sub->add_flag("--collect", o->collect,
                "run nothing; gather the points' metrics.json (after a cluster ran jobs.txt)");
  sub->callback([o] { SetExitCode(Sweep(*o)); });
});

}  // namespace
}  // namespace armlab::app
