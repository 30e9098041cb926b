// `armlab ik`: inverse kinematics of target poses from a CSV file (or random reachable poses),
// solutions and residuals to a CSV file, a summary on stdout.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "app/command.h"
#include "control/ik.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"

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
};

const char* kFields[] = {"x", "y", "z", "qw", "qx", "qy", "qz"};

std::vector<Eigen::Isometry3d> ReadTargets(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ": cannot open the targets file");
  std::vector<Eigen::Isometry3d> poses;
  std::string line;
  int line_no = 0;
  bool first_data = true;
  while (std::getline(in, line)) {
    ++line_no;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto nb = line.find_first_not_of(" \t");
    if (nb == std::string::npos || line[nb] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    double v[7];
    bool header = false;
    for (size_t c = 0; c < cells.size() && c < 7; ++c) {
      const char* s = cells[c].c_str();
      char* end = nullptr;
      v[c] = std::strtod(s, &end);
      while (end && (*end == ' ' || *end == '\t')) ++end;
      const bool ok = end != s && *end == '\0' && std::isfinite(v[c]);
      if (!ok) {
        if (first_data && c == 0) {  // a header row such as x,y,z,qw,qx,qy,qz
          header = true;
          break;
        }
        throw InputError(path + ": line " + std::to_string(line_no) + ", column " +
                         std::to_string(c + 1) + " (" + kFields[c] +
                         "): expected a number, found '" + cells[c] + "'");
      }
    }
    first_data = false;
    if (header) continue;
    if (cells.size() != 7) {
      throw InputError(path + ": line " + std::to_string(line_no) + ": expected 7 columns " +
                       "(x,y,z,qw,qx,qy,qz), found " + std::to_string(cells.size()));
    }
    Eigen::Quaterniond quat(v[3], v[4], v[5], v[6]);
    const double norm = quat.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      std::ostringstream msg;
      msg << path << ": line " << line_no << ", columns 4-7 (qw,qx,qy,qz): not a unit "
          << "quaternion (norm " << norm << ")";
      throw InputError(msg.str());
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = quat.normalized().toRotationMatrix();
    T.translation() << v[0], v[1], v[2];
    poses.push_back(T);
  }
  if (poses.empty()) throw InputError(path + ": no target poses");
  return poses;
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = static_cast<size_t>(std::ceil(p * static_cast<double>(v.size()))) - 1;
  return v[std::min(i, v.size() - 1)];
}

void RunIk(const IkArgs& a) {
  if (a.targets.empty() == (a.random == 0))
    throw InputError("ik: give exactly one of --targets FILE and --random N");
  LoadOptions lo;
  lo.base_link = a.base;
  lo.tip_link = a.tip;
  const ArmModel model = LoadUrdf(a.urdf, lo);
  const int n = model.dof();
  control::IkOptions opt;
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

  std::vector<Eigen::Isometry3d> targets;
  if (a.random > 0) {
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
  } else {
    targets = ReadTargets(a.targets);
  }
  if (!a.write_targets.empty()) {
    std::ofstream t(a.write_targets);
    if (!t) throw InputError(a.write_targets + ": cannot write");
    t << "x,y,z,qw,qx,qy,qz\n" << std::setprecision(17);
    for (const auto& T : targets) {
      const Eigen::Quaterniond qt(T.linear());
      t << T.translation().x() << ',' << T.translation().y() << ',' << T.translation().z() << ','
        << qt.w() << ',' << qt.x() << ',' << qt.y() << ',' << qt.z() << '\n';
    }
  }

  std::ofstream out;
  if (!a.out.empty()) {
    out.open(a.out);
    if (!out) throw InputError(a.out + ": cannot write");
    for (int i = 0; i < n; ++i) out << 'q' << i + 1 << "_rad,";
    out << "status,iterations,position_error_m,rotation_error_rad,time_us\n";
    out << std::setprecision(17);
  }
  control::IkSolver solver(model);
  Eigen::VectorXd seed = Eigen::VectorXd::Zero(n);
  std::vector<double> iters, micros;
  int ok = 0;
  std::vector<size_t> failed;
  for (size_t k = 0; k < targets.size(); ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const control::IkResult& r = solver.Solve(targets[k], seed, opt);
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    const bool good = r.position_error <= a.tol_pos && r.rotation_error <= a.tol_rot;
    ok += good;
    if (!good) failed.push_back(k);
    iters.push_back(r.iterations);
    micros.push_back(us);
    if (a.warm) seed = r.q;
    if (out) {
      for (int i = 0; i < n; ++i) out << r.q[i] << ',';
      out << control::ToString(r.status) << ',' << r.iterations << ',' << r.position_error << ','
          << r.rotation_error << ',' << us << '\n';
    }
  }
  const double rate = 100.0 * ok / static_cast<double>(targets.size());
  std::cout << "ik: solver " << a.solver << (a.warm ? " (warm)" : " (cold, restarts ")
            << (a.warm ? "" : std::to_string(opt.restarts) + ")") << ", " << targets.size()
            << " targets, tolerance " << a.tol_pos << " m / " << a.tol_rot << " rad\n"
            << "  success    " << ok << "/" << targets.size() << " (" << std::fixed
            << std::setprecision(2) << rate << " %)\n"
            << std::defaultfloat << std::setprecision(6) << "  iterations median "
            << Percentile(iters, 0.5) << ", p99 " << Percentile(iters, 0.99) << "\n"
            << "  time (us)  median " << Percentile(micros, 0.5) << ", p99 "
            << Percentile(micros, 0.99) << "\n";
  for (size_t i = 0; i < failed.size() && i < 20; ++i)
    std::cerr << "ik: target " << failed[i] + 1 << " not solved\n";
  if (failed.size() > 20) std::cerr << "ik: ... and " << failed.size() - 20 << " more\n";
  if (!failed.empty()) SetExitCode(1);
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
                "uniform joint vectors within the limits)");
  c->add_option("--seed", args->seed, "RNG seed of --random and of the restarts")
      ->capture_default_str();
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
                "per attempt (default 100 for dls, 5000 for the gradient solvers)");
  c->add_option("--restarts", args->restarts,
                "random restarts after a failed attempt (default 30 cold, 0 warm)");
  c->add_option("--tol-pos", args->tol_pos, "success: position error (m)")->capture_default_str();
  c->add_option("--tol-rot", args->tol_rot, "success: rotation error (rad)")->capture_default_str();
  c->callback([args] { RunIk(*args); });
});

}  // namespace
}  // namespace armlab::app
