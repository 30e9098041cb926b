// `armlab sim`: runs the Bullet plant alone (no controller): a free fall, a torque profile, with
// friction, joint disturbances and a tip force, and writes DIR/sim.csv (first column `time`, SI
// units in the column names) plus DIR/sim.json (the settings of the run, and its "status":
// finished, diverged or interrupted). The files land atomically (app/lab/output_dir.h);
// SIGINT / SIGTERM stop the run between two steps and write what exists (exit 1).
//
// Profiles (--torque-profile, --tau-d), summed with '+':
//   zero | gravity (G(q) of the analytic model, holds the arm) | const:V | sin:A:W (A sin(W t),
//   W in rad/s) | step:T:V (V from t = T on) | file:PATH (CSV: time, then one column per joint;
//   zero-order hold). V and A are one value for every joint or one per joint, comma-separated.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "app/command.h"
#include "app/lab/output_dir.h"
#include "app/stop_signal.h"
#include "engine/model/dynamics.h"
#include "engine/model/input_file.h"
#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"
#include "engine/plant/bullet_plant.h"

namespace armlab::app {
namespace {

struct SimOptions {
  std::string urdf, base, tip;
  std::string gravity = "model";
  double duration = 2.0;
  double dt = 1e-3;
  std::string integrator = "rk4";
  int substeps = 1;
  std::string torque_profile = "zero";
  std::string tau_d = "zero";
  std::string q0, qd0;
  std::string coulomb, viscous;
  std::string coulomb_model = "stick-slip";
  std::string tip_force;
  double tip_force_at = 0.0;
  bool joint_limits = false;
  bool torque_limits = false;
  int log_every = 1;
  std::string out;
};

std::vector<double> ParseNumbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !std::isfinite(v)) throw std::invalid_argument(item);
      out.push_back(v);
    } catch (const std::exception&) {
      throw InputError(what + ": '" + item + "' is not a number");
    }
  }
  if (out.empty()) throw InputError(what + ": expected a number or a comma-separated list");
  return out;
}

// One value for every joint, or exactly n values.
Eigen::VectorXd JointVector(const std::string& text, int n, const std::string& what) {
  const std::vector<double> v = ParseNumbers(text, what);
  if (v.size() == 1) return Eigen::VectorXd::Constant(n, v[0]);
  if (static_cast<int>(v.size()) != n) {
    throw InputError(what + ": expected 1 or " + std::to_string(n) + " values, got " +
                     std::to_string(v.size()));
  }
  return Eigen::Map<const Eigen::VectorXd>(v.data(), n);
}

// A joint-torque profile tau(t, q), parsed from the grammar above.
class Profile {
 public:
  Profile(const std::string& spec, const ArmModel& model, const std::string& what, bool allow_g)
      : model_(model), data_(model), n_(model.dof()) {
    std::stringstream ss(spec);
    std::string term;
    while (std::getline(ss, term, '+')) AddTerm(term, what, allow_g);
    if (terms_.empty()) throw InputError(what + ": empty profile");
  }

  Eigen::VectorXd operator()(double t, const Eigen::VectorXd& q) {
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(n_);
    for (const Term& term : terms_) {
      switch (term.kind) {
        case Kind::kZero:
          break;
        case Kind::kGravity:
          tau += GravityTorques(model_, data_, q);
          break;
        case Kind::kConst:
          tau += term.value;
          break;
        case Kind::kSin:
          tau += term.value * std::sin(term.a * t);
          break;
        case Kind::kStep:
          if (t >= term.a - 1e-12) tau += term.value;
          break;
        case Kind::kFile: {
          size_t row = 0;
          while (row + 1 < term.times.size() && term.times[row + 1] <= t + 1e-12) ++row;
          if (!term.times.empty() && t + 1e-12 >= term.times[0]) tau += term.rows[row];
          break;
        }
      }
    }
    return tau;
  }

 private:
  enum class Kind { kZero, kGravity, kConst, kSin, kStep, kFile };
  struct Term {
    Kind kind = Kind::kZero;
    Eigen::VectorXd value;
    double a = 0.0;
    std::vector<double> times;
    std::vector<Eigen::VectorXd> rows;
  };

  void AddTerm(const std::string& term, const std::string& what, bool allow_g) {
    std::vector<std::string> parts;
    std::stringstream ss(term);
    std::string p;
    while (std::getline(ss, p, ':')) parts.push_back(p);
    const std::string kind = parts.empty() ? "" : parts[0];
    const auto expect = [&](size_t count, const char* form) {
      if (parts.size() != count) {
        throw InputError(what + ": '" + term + "' should read " + form);
      }
    };
    Term t;
    if (kind == "zero") {
      expect(1, "zero");
    } else if (kind == "gravity") {
      expect(1, "gravity");
      if (!allow_g) throw InputError(what + ": 'gravity' is only a torque profile");
      t.kind = Kind::kGravity;
    } else if (kind == "const") {
      expect(2, "const:V");
      t.kind = Kind::kConst;
      t.value = JointVector(parts[1], n_, what);
    } else if (kind == "sin") {
      expect(3, "sin:A:W (A sin(W t), W in rad/s)");
      t.kind = Kind::kSin;
      t.value = JointVector(parts[1], n_, what);
      t.a = ParseNumbers(parts[2], what).at(0);
    } else if (kind == "step") {
      expect(3, "step:T:V");
      t.kind = Kind::kStep;
      t.a = ParseNumbers(parts[1], what).at(0);
      t.value = JointVector(parts[2], n_, what);
    } else if (kind == "file") {
      if (parts.size() < 2) throw InputError(what + ": '" + term + "' should read file:PATH");
      std::string path = term.substr(5);
      t.kind = Kind::kFile;
      ReadFile(path, what, t);
    } else {
      throw InputError(what + ": unknown profile '" + term +
                       "' (zero, gravity, const:V, sin:A:W, step:T:V, file:PATH)");
    }
    terms_.push_back(t);
  }

  void ReadFile(const std::string& path, const std::string& what, Term& t) {
    std::istringstream in(ReadInputFile(path, kTorqueCsvFile));
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
      ++line_no;
      if (line.empty() || line[0] == '#') continue;
      if (line_no == 1 && !(std::isdigit(static_cast<unsigned char>(line[0])) || line[0] == '-' ||
                            line[0] == '.' || line[0] == '+')) {
        continue;  // header
      }
      const std::string where = path + " line " + std::to_string(line_no);
      const std::vector<double> v = ParseNumbers(line, where);
      if (static_cast<int>(v.size()) != n_ + 1) {
        throw InputError(where + ": expected time and " + std::to_string(n_) + " torques, got " +
                         std::to_string(v.size()) + " values");
      }
      if (!t.times.empty() && v[0] < t.times.back()) {
        throw InputError(where + ": time goes backwards");
      }
      t.times.push_back(v[0]);
      t.rows.push_back(Eigen::Map<const Eigen::VectorXd>(v.data() + 1, n_));
    }
    if (t.times.empty()) throw InputError(what + ": " + path + " has no data rows");
  }

  const ArmModel& model_;
  ArmData data_;
  int n_;
  std::vector<Term> terms_;
};

Eigen::Vector3d ParseGravity(const SimOptions& o, const ArmModel& model) {
  const std::string& g = o.gravity;
  if (g == "model") return model.gravity;
  if (g == "r7") return R7Mapping::Fitted().Gravity();
  if (g == "naive") return R7Mapping::NaiveGravity();
  const std::vector<double> v = ParseNumbers(g, "--gravity");
  if (v.size() != 3) throw InputError("--gravity: expected model, r7, naive or GX,GY,GZ");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// Potential + kinetic energy of the analytic model (a check on the plant: constant in free
// motion without friction).
double Energy(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
              const Eigen::VectorXd& qd) {
  ForwardKinematics(model, data, q);
  double V = 0.0;
  for (int i = 0; i < model.dof(); ++i) {
    V -= model.bodies[i].mass * model.gravity.dot(data.oMb[i] * model.bodies[i].com);
  }
  const Eigen::MatrixXd& M = MassMatrix(model, data, q);
  return V + 0.5 * qd.dot(M * qd);
}

void WriteHeader(std::ostream& csv, const ArmModel& model) {
  csv << "time";
  const int n = model.dof();
  auto unit = [&](int j, const char* rot, const char* lin) {
    return model.joints[j].type == JointType::kPrismatic ? lin : rot;
  };
  const char* groups[][3] = {
      {"q", "rad", "m"},    {"qd", "rad_s", "m_s"}, {"tau", "Nm", "N"}, {"friction", "Nm", "N"},
      {"tau_d", "Nm", "N"}, {"tau_ext", "Nm", "N"}, {"rho", "Nm", "N"}, {"tau_limit", "Nm", "N"}};
  for (const auto& g : groups) {
    for (int j = 0; j < n; ++j) csv << "," << g[0] << "_" << j + 1 << "_" << unit(j, g[1], g[2]);
  }
  csv << ",tip_x_m,tip_y_m,tip_z_m,energy_J,saturated_joints,joints_at_limit\n";
}

void WriteRow(std::ostream& csv, const BulletPlant& plant, const ArmModel& model, ArmData& data) {
  const PlantState& s = plant.state();
  csv << s.t;
  for (const Eigen::VectorXd* v :
       {&s.q, &s.qd, &s.tau, &s.friction, &s.tau_d, &s.tau_ext, &s.rho, &s.tau_limit}) {
    for (int j = 0; j < v->size(); ++j) csv << "," << (*v)[j];
  }
  const Eigen::Vector3d tip = plant.FramePose(-1).translation();
  csv << "," << tip.x() << "," << tip.y() << "," << tip.z() << "," << Energy(model, data, s.q, s.qd)
      << "," << s.saturated.sum() << "," << s.at_limit.sum() << "\n";
}

// The flags' bounds, before any work (bounded work: at most 1e8 plant steps).
void CheckSimOptions(const SimOptions& o) {
  if (o.out.empty()) throw InputError("--out: an output directory is required");
  if (!(o.dt > 0.0)) throw InputError("--dt: must be > 0 s");
  if (!(o.duration >= 0.0)) throw InputError("--duration: must be >= 0 s");
  if (o.substeps < 1) throw InputError("--substeps: must be >= 1");
  if (o.log_every < 1) throw InputError("--log-every: must be >= 1");
  // Bounded work: at most 1e8 plant steps.
  if (o.duration / o.dt > 1e8) {
    std::ostringstream msg;
    msg << "--duration / --dt: " << o.duration << " s / " << o.dt << " s is " << o.duration / o.dt
        << " steps, more than the limit of 1e8";
    throw InputError(msg.str());
  }
}

PlantOptions MakePlantOptions(const SimOptions& o) {
  PlantOptions po;
  po.dt = o.dt;
  po.substeps = o.substeps;
  if (!ParseIntegrator(o.integrator, &po.integrator)) {
    throw InputError("--integrator: '" + o.integrator + "' (expected rk4, euler or bullet-rk4)");
  }
  po.coulomb = o.coulomb_model == "explicit" ? CoulombModel::kExplicit : CoulombModel::kStickSlip;
  po.joint_limits = o.joint_limits;
  po.torque_limits = o.torque_limits;
  return po;
}

// --coulomb and --viscous, one coefficient per joint (zero when not given).
struct SimFriction {
  Eigen::VectorXd fc, fv;
};

SimFriction ParseFriction(const SimOptions& o, int n) {
  const Eigen::VectorXd fc =
      o.coulomb.empty() ? Eigen::VectorXd::Zero(n) : JointVector(o.coulomb, n, "--coulomb");
  const Eigen::VectorXd fv =
      o.viscous.empty() ? Eigen::VectorXd::Zero(n) : JointVector(o.viscous, n, "--viscous");
  if ((fc.array() < 0).any() || (fv.array() < 0).any()) {
    throw InputError("--coulomb/--viscous: friction coefficients must be >= 0");
  }
  return {fc, fv};
}

Eigen::Vector3d ParseTipForce(const SimOptions& o) {
  if (o.tip_force.empty()) return Eigen::Vector3d::Zero();
  const std::vector<double> f = ParseNumbers(o.tip_force, "--tip-force");
  if (f.size() != 3) throw InputError("--tip-force: expected FX,FY,FZ in N (base frame)");
  return Eigen::Vector3d(f[0], f[1], f[2]);
}

// sim.json's settings of the run (the status is added when it ends).
nlohmann::json SimMeta(const SimOptions& o, const ArmModel& model, const PlantOptions& po,
                       const SimFriction& f, const Eigen::Vector3d& tip_force) {
  const int n = model.dof();
  return {{"urdf", o.urdf},
          {"base_link", model.base_link},
          {"tip_link", model.tip_link},
          {"gravity_m_s2", {model.gravity.x(), model.gravity.y(), model.gravity.z()}},
          {"duration_s", o.duration},
          {"dt_s", o.dt},
          {"integrator", IntegratorName(po.integrator)},
          {"substeps", o.substeps},
          {"torque_profile", o.torque_profile},
          {"tau_d", o.tau_d},
          {"coulomb_Nm", std::vector<double>(f.fc.data(), f.fc.data() + n)},
          {"viscous_Nms", std::vector<double>(f.fv.data(), f.fv.data() + n)},
          {"coulomb_model", o.coulomb_model},
          {"tip_force_N", {tip_force.x(), tip_force.y(), tip_force.z()}},
          {"tip_force_at_s", o.tip_force_at},
          {"joint_limits", o.joint_limits},
          {"torque_limits", o.torque_limits}};
}

int RunSim(const SimOptions& o) {
  CatchStopSignals();
  CheckSimOptions(o);
  ArmModel model = LoadUrdf(o.urdf, LoadOptions{o.base, o.tip});
  model.gravity = ParseGravity(o, model);
  const int n = model.dof();
  const PlantOptions po = MakePlantOptions(o);
  BulletPlant plant(model, po);
  const SimFriction friction = ParseFriction(o, n);
  plant.SetFriction(friction.fc, friction.fv);
  const Eigen::VectorXd q0 = o.q0.empty() ? Eigen::VectorXd::Zero(n) : JointVector(o.q0, n, "--q0");
  const Eigen::VectorXd qd0 =
      o.qd0.empty() ? Eigen::VectorXd::Zero(n) : JointVector(o.qd0, n, "--qd0");
  plant.Reset(q0, qd0);
  Profile torque(o.torque_profile, model, "--torque-profile", true);
  Profile disturbance(o.tau_d, model, "--tau-d", false);
  const Eigen::Vector3d tip_force = ParseTipForce(o);

  // The folder before any work: locked, files written into its temporary folder, renamed
  // into place at the end (sim.json last: its "status" says how the run ended).
  sim::OutputDir out(o.out);
  const std::string csv_path = (std::filesystem::path(o.out) / "sim.csv").string();
  const std::string staged_csv = out.staging() + "/sim.csv";
  std::ofstream csv(staged_csv);
  if (!csv) throw InputError("--out: cannot write " + staged_csv);
  csv << std::setprecision(12);
  nlohmann::json meta = SimMeta(o, model, po, friction, tip_force);
  // sim.csv complete up to its last row, sim.json with how the run ended, both moved into
  // place (a write error: exit 1 naming the file, the folder as it was).
  const auto finish = [&](const std::string& status, const std::string& message, long steps_done) {
    CheckWritten(csv, csv_path);
    csv.close();
    if (!csv) throw RunFailure("could not finish writing " + csv_path);
    meta["status"] = status;
    if (!message.empty()) meta["message"] = message;
    meta["steps"] = steps_done;
    sim::WriteTextFile(out.staging() + "/sim.json",
                       meta.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n");
    out.Commit({"sim.csv", "sim.json"}, "sim.json");
  };
  WriteHeader(csv, model);
  ArmData data(model);
  WriteRow(csv, plant, model, data);

  const long steps = std::lround(o.duration / o.dt);
  const auto wall0 = std::chrono::steady_clock::now();
  bool force_on = false;
  // The plant through the hardware seam (engine/model/robot_interface.h): read, then write.
  RobotInterface& robot = plant;
  std::string why;
  if (!robot.Activate(&why)) throw RunFailure("sim: cannot start the plant: " + why);
  JointState js;
  long k = 0;
  for (; k < steps && !StopRequested(); ++k) {
    robot.Read(&js);
    const double t = js.t;
    if (!force_on && tip_force.norm() > 0.0 && t + 1e-12 >= o.tip_force_at) {
      plant.SetFrameWrench(-1, tip_force);
      force_on = true;
    }
    plant.SetJointDisturbance(disturbance(t, js.q));
    if (!robot.Write(torque(t, js.q))) {
      std::ostringstream msg;
      msg << "plant diverged at t = " << t << " s: " << plant.state().divergence_reason;
      finish("diverged", msg.str(), k);
      throw RunFailure(msg.str() + " (log up to there in " + csv_path + ")");
    }
    if ((k + 1) % o.log_every == 0 || k + 1 == steps) WriteRow(csv, plant, model, data);
  }
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (k < steps) {
    std::ostringstream msg;
    msg << "interrupted by " << StopSignalName() << " at t = " << plant.state().t << " s (" << k
        << " of " << steps << " steps)";
    finish("interrupted", msg.str(), k);
    throw RunFailure("sim: " + msg.str() + "; wrote what exists in " + o.out);
  }
  finish("finished", "", steps);
  std::cout << "sim: " << model.source << " (" << n << " joints), " << steps << " steps of " << o.dt
            << " s with " << IntegratorName(po.integrator) << " x" << o.substeps << ", gravity ("
            << model.gravity.transpose() << ") m/s^2\n"
            << "sim: final q = (" << plant.state().q.transpose() << ")\n"
            << "sim: wrote " << csv_path << "; " << wall << " s wall ("
            << (wall > 0 ? o.duration / wall : 0.0) << "x real time)\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<SimOptions>();
  auto* sub = root.add_subcommand(
      "sim",
      "Run the Bullet plant alone (free fall, torque profile, friction, disturbances) and write "
      "DIR/sim.csv");
  AddChainOptions(sub, &o->urdf, &o->base, &o->tip);
  sub->add_option("--gravity", o->gravity,
                  "model (the URDF's: (0,0,-9.81) unless it has <gravity>; the paper asset "
                  "carries the one derived from the real robot), r7 (that derived gravity), "
                  "naive (-9.81 z0) or GX,GY,GZ")
      ->default_val("model");
  sub->add_option("--duration", o->duration, "simulated time, s (at most 1e8 steps)")
      ->default_val(2.0)
      ->check(FiniteIn(0.0, 86400.0, false));
  sub->add_option("--dt", o->dt, "plant step, s")
      ->default_val(1e-3)
      ->check(FiniteIn(1e-6, 0.1, false));
  sub->add_option("--integrator", o->integrator,
                  "rk4 (default), euler (Bullet's semi-implicit step) or bullet-rk4 (Bullet's "
                  "own RK4 in btMultiBodyDynamicsWorld)")
      ->default_val("rk4");
  sub->add_option("--substeps", o->substeps, "physics substeps per step")
      ->default_val(1)
      ->check(CLI::Range(1, 1000));
  sub->add_option("--torque-profile", o->torque_profile,
                  "zero | gravity | const:V | sin:A:W | step:T:V | file:PATH, summed with '+'")
      ->default_val("zero");
  sub->add_option("--tau-d", o->tau_d,
                  "external joint torque, same grammar without gravity (paper: sin:0.8:1)")
      ->default_val("zero");
  sub->add_option("--q0", o->q0, "initial joint positions, rad or m (one value or one per joint)");
  sub->add_option("--qd0", o->qd0, "initial joint velocities");
  sub->add_option("--coulomb", o->coulomb, "Coulomb friction Fc per joint, N m (paper: 2)");
  sub->add_option("--viscous", o->viscous, "viscous friction Fv per joint, N m s (paper: 0.8)");
  sub->add_option("--coulomb-model", o->coulomb_model,
                  "stick-slip (sign(0) in [-1, 1], joints stick) or explicit (sign(0) = 0)")
      ->check(CLI::IsMember({"stick-slip", "explicit"}))
      ->default_val("stick-slip");
  sub->add_option("--tip-force", o->tip_force, "force at the tip frame, FX,FY,FZ N (base frame)");
  sub->add_option("--tip-force-at", o->tip_force_at, "time the tip force steps on, s")
      ->default_val(0.0)
      ->check(FiniteIn(0.0, 86400.0, false));
  sub->add_flag("--joint-limits", o->joint_limits, "inelastic stops at the URDF limits");
  sub->add_flag("--torque-limits", o->torque_limits, "clamp torques to the URDF effort limits");
  sub->add_option("--log-every", o->log_every, "write every N-th step")
      ->default_val(1)
      ->check(CLI::Range(1, 1000000000));
  sub->add_option("--out", o->out, "output directory (sim.csv, sim.json)")->required();
  sub->callback([o] { SetExitCode(RunSim(*o)); });
});

}  // namespace
}  // namespace armlab::app
