// `armlab ik`: inverse kinematics of target poses from a CSV file (or random reachable poses),
// solutions and residuals to a CSV file, a summary on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/lab/output_dir.h"
#include "app/stop_signal.h"
#include "control/ik.h"
#include "engine/model/dynamics.h"
#include "engine/model/input_file.h"
#include "engine/model/model.h"
#include "engine/model/pose_csv.h"

namespace armlab::app {
namespace {

struct IkArgs {
  std::string urdf, targets, out, solver = "dls", write_targets, base, tip;
  bool warm = false;
  int random = 0;
  unsigned seed = 1;
  int max_iterations = -1;
  int restarts = -1;
  double tol_pos = 1e-9, tol_rot = 1e-8;
  double max_work = 1e9;  // joint-iterations (rows x attempts x iterations x joints)
};

std::vector<Eigen::Isometry3d> ReadTargets(const std::string& path) {
  std::istringstream in(ReadInputFile(path, kPoseCsvFile));
  return ReadPoseCsv(in, path);
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

// The solver's options from the flags; `cold` is what --warm falls back on: the first row, and
// a row whose warm start failed, are solved cold (from q = 0 with the random restarts), so that
// one bad row does not poison the rest of the path.
struct IkPlan {
  control::IkOptions opt, cold;
};

IkPlan PlanSolves(const IkArgs& a) {
  IkPlan p;
  control::IkOptions& opt = p.opt;
  try {
    opt.solver = control::ParseIkSolver(a.solver);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--solver: ") + e.what());
  }
  opt.tol_position = a.tol_pos;
  opt.tol_rotation = a.tol_rot;
  opt.seed = a.seed;
  const bool gradient = opt.solver != control::IkSolverType::kDls;
  opt.max_iterations = a.max_iterations > 0 ? a.max_iterations : (gradient ? 5000 : 100);
  opt.restarts = a.restarts >= 0 ? a.restarts : (a.warm ? 0 : 30);
  p.cold = opt;
  p.cold.restarts = a.restarts >= 0 ? std::max(a.restarts, 1) : 30;
  return p;
}

// --random N: forward kinematics of uniform joint vectors within the limits; else --targets.
std::vector<Eigen::Isometry3d> MakeTargets(const IkArgs& a, const ArmModel& model) {
  if (a.random == 0) return ReadTargets(a.targets);
  std::vector<Eigen::Isometry3d> targets;
  const int n = model.dof();
  std::mt19937 rng(a.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  ArmData data(model);
  const Eigen::VectorXd lo_q = model.LowerLimits(), hi_q = model.UpperLimits();
  Eigen::VectorXd q(n);
  for (int k = 0; k < a.random; ++k) {
    for (int i = 0; i < n; ++i) {
      const double l = std::isfinite(lo_q[i]) ? lo_q[i] : -M_PI;
      const double h = std::isfinite(hi_q[i]) ? hi_q[i] : M_PI;
      q[i] = l + (h - l) * u(rng);
    }
    targets.push_back(TipPose(model, data, q));
  }
  return targets;
}

// The work bound, before any solve: the worst case, every row through every attempt.
void CheckWorkBound(const IkArgs& a, const IkPlan& p, size_t rows, int n) {
  const double attempts = 1.0 + std::max(p.opt.restarts, a.warm ? p.cold.restarts : p.opt.restarts);
  const double work = static_cast<double>(rows) * attempts * p.opt.max_iterations * n;
  if (work <= a.max_work) return;
  std::ostringstream os;
  os << "ik: " << rows << " target rows x " << attempts << " attempts (1 + --restarts) x "
     << p.opt.max_iterations << " --max-iterations x " << n << " joints = " << work
     << " joint-iterations at worst, more than --max-work " << a.max_work
     << " (about 60 ns each); give fewer rows, fewer restarts or iterations, or raise "
        "--max-work";
  throw InputError(os.str());
}

void WriteTargets(sim::OutputFile& file, const std::string& path,
                  const std::vector<Eigen::Isometry3d>& targets) {
  std::ofstream t(file.staging());
  if (!t) throw InputError(path + ": cannot write");
  t << "x,y,z,qw,qx,qy,qz\n" << std::setprecision(17);
  for (const auto& T : targets) {
    const Eigen::Quaterniond qt(T.linear());
    t << T.translation().x() << ',' << T.translation().y() << ',' << T.translation().z() << ','
      << qt.w() << ',' << qt.x() << ',' << qt.y() << ',' << qt.z() << '\n';
  }
  CheckWritten(t, path);
  t.close();
  file.Commit();
}

// What the solve loop measured: per-row iterations and times, the rows solved and failed.
struct IkTally {
  std::vector<double> iters, micros;
  int ok = 0;
  std::vector<size_t> failed;
  size_t done = 0;  // rows solved (all of them unless a signal stopped the loop)
};

// Solves every row (until a signal stops the loop between rows), one CSV row each to `out` when
// it is open.
IkTally SolveAll(const IkArgs& a, const IkPlan& p, const ArmModel& model,
                 const std::vector<Eigen::Isometry3d>& targets, std::ofstream& out) {
  const int n = model.dof();
  control::IkSolver solver(model);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd seed = zero;
  bool seed_good = false;  // --warm: the previous row was solved
  IkTally t;
  auto solved = [&](const control::IkResult& r) {
    return r.position_error <= a.tol_pos && r.rotation_error <= a.tol_rot;
  };
  for (size_t k = 0; k < targets.size() && !StopRequested(); ++k, ++t.done) {
    const auto t0 = std::chrono::steady_clock::now();
    const control::IkResult* rp = nullptr;
    if (a.warm && seed_good) {
      rp = &solver.Solve(targets[k], seed, p.opt);
      if (!solved(*rp)) rp = nullptr;  // fall back on the cold restarts
    }
    if (!rp) rp = &solver.Solve(targets[k], a.warm ? zero : seed, a.warm ? p.cold : p.opt);
    const control::IkResult& r = *rp;
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const bool good = solved(r);
    t.ok += good;
    if (!good) t.failed.push_back(k);
    t.iters.push_back(r.iterations);
    t.micros.push_back(us);
    if (a.warm && good) seed = r.q;
    seed_good = good;
    if (out) {
      for (int i = 0; i < n; ++i) out << r.q[i] << ',';
      out << control::ToString(r.status) << ',' << r.iterations << ',' << r.position_error << ','
          << r.rotation_error << ',' << us << '\n';
    }
  }
  return t;
}

void PrintSummary(const IkArgs& a, const IkPlan& p, size_t rows, const IkTally& t) {
  const double rate = t.done ? 100.0 * t.ok / static_cast<double>(t.done) : 0.0;
  std::cout << "ik: solver " << a.solver << (a.warm ? " (warm)" : " (cold, restarts ")
            << (a.warm ? "" : std::to_string(p.opt.restarts) + ")") << ", " << rows
            << " targets, tolerance " << a.tol_pos << " m / " << a.tol_rot << " rad\n"
            << "  success    " << t.ok << "/" << t.done << " (" << std::fixed
            << std::setprecision(2) << rate << " %)\n"
            << std::defaultfloat << std::setprecision(6) << "  iterations median "
            << Percentile(t.iters, 0.5) << ", p99 " << Percentile(t.iters, 0.99) << "\n"
            << "  time (us)  median " << Percentile(t.micros, 0.5) << ", p99 "
            << Percentile(t.micros, 0.99) << "\n";
  for (size_t i = 0; i < t.failed.size() && i < 20; ++i)
    std::cerr << "ik: target " << t.failed[i] + 1 << " not solved\n";
  if (t.failed.size() > 20) std::cerr << "ik: ... and " << t.failed.size() - 20 << " more\n";
}

void RunIk(const IkArgs& a) {
  CatchStopSignals();
  if (a.targets.empty() == (a.random == 0))
    throw InputError("ik: give exactly one of --targets FILE and --random N");
  LoadOptions lo;
  lo.base_link = a.base;
  lo.tip_link = a.tip;
  const ArmModel model = LoadUrdf(a.urdf, lo);
  const int n = model.dof();
  const IkPlan plan = PlanSolves(a);
  const std::vector<Eigen::Isometry3d> targets = MakeTargets(a, model);
  CheckWorkBound(a, plan, targets.size(), n);
  // The output files before any work: locked, written beside, renamed at the end.
  std::unique_ptr<sim::OutputFile> out_file, targets_file;
  if (!a.out.empty()) out_file = std::make_unique<sim::OutputFile>(a.out, "--out");
  if (!a.write_targets.empty())
    targets_file = std::make_unique<sim::OutputFile>(a.write_targets, "--write-targets");
  if (targets_file) WriteTargets(*targets_file, a.write_targets, targets);

  std::ofstream out;
  if (out_file) {
    out.open(out_file->staging());
    if (!out) throw InputError(a.out + ": cannot write");
    for (int i = 0; i < n; ++i) out << 'q' << i + 1 << "_rad,";
    out << "status,iterations,position_error_m,rotation_error_rad,time_us\n";
    out << std::setprecision(17);
  }
  const IkTally tally = SolveAll(a, plan, model, targets, out);
  const bool interrupted = tally.done < targets.size();
  const std::string note = interrupted ? "interrupted by " + StopSignalName() + " after " +
                                             std::to_string(tally.done) + " of " +
                                             std::to_string(targets.size()) + " targets"
                                       : "";
  if (out_file) {
    // Whole rows only (the loop stops between rows), then the marker as a comment line.
    if (interrupted) out << "# " << note << "\n";
    CheckWritten(out, a.out);
    out.close();
    out_file->Commit();
  }
  PrintSummary(a, plan, targets.size(), tally);
  if (interrupted) {
    throw RunFailure("ik: " + note + (out_file ? "; wrote those rows to " + a.out : ""));
  }
  if (!tally.failed.empty()) SetExitCode(1);
}

const Registrar kRegistrar([](CLI::App& root) {
  auto args = std::make_shared<IkArgs>();
  args->urdf = AssetPath("r7f_arm.urdf");
  CLI::App* c = root.add_subcommand(
      "ik",
      "Inverse kinematics of target poses (rows x,y,z,qw,qx,qy,qz in the chain's base frame)");
  AddChainOptions(c, &args->urdf, &args->base, &args->tip);
  c->add_option("--targets", args->targets, "target poses CSV");
  c->add_option("--random", args->random,
                "instead of --targets: N random reachable poses (FK of "
                "uniform joint vectors within the limits)")
      ->check(CLI::Range(1, 1000000));
  c->add_option("--seed", args->seed, "RNG seed of --random and of the restarts")
      ->capture_default_str()
      ->check(WholeNumber(0, UINT32_MAX));
  c->add_option("--write-targets", args->write_targets, "write the targets used to this CSV");
  c->add_option("--out", args->out, "solutions CSV: q1..qN, status, iterations, errors, time");
  c->add_option("--solver", args->solver,
                "igdik | gradnorm | dls. igdik is the paper's IGDIK (Eqs. 11-13), a path "
                "tracker: warm along a path (--warm, each row seeded with the previous "
                "solution) it converges, as the paper uses it; cold on random poses it "
                "converges on few targets and stops at the iteration cap on the others "
                "(docs/paper-reproduction.md, Table 1). dls is the cold solver")
      ->capture_default_str();
  c->add_flag("--warm", args->warm, "seed each row from the previous solution (paths)");
  c->add_option("--max-iterations", args->max_iterations,
                "per attempt (default 100 for dls, 5000 for the gradient solvers)")
      ->check(CLI::Range(1, 1000000));
  c->add_option("--restarts", args->restarts,
                "random restarts after a failed attempt (default 30 cold, 0 warm)")
      ->check(CLI::Range(0, 10000));
  c->add_option("--max-work", args->max_work,
                "work bound in joint-iterations: rows x (1 + restarts) x max-iterations x "
                "joints at most this (checked before solving)")
      ->capture_default_str()
      ->check(FiniteIn(1.0, 1e15, false));
  c->add_option("--tol-pos", args->tol_pos, "success: position error (m)")
      ->capture_default_str()
      ->check(FiniteIn(1e-15, 1.0, false));
  c->add_option("--tol-rot", args->tol_rot, "success: rotation error (rad)")
      ->capture_default_str()
      ->check(FiniteIn(1e-15, 3.2, false));
  c->callback([args] { RunIk(*args); });
});

}  // namespace
}  // namespace armlab::app
