// Scaling over generated serial chains of 6, 12, 24, 48 and 96 revolute joints: the model
// algorithms and the Bullet plant step (RK4, 1 ms) with and without the paper's friction.
// Every row carries `per_joint` (time per step / n). Ratios against PlantFriction/n:N/baseline
// (the same RK4 step without friction):
//   ours     stick-slip friction 2 sign(qd) + 0.8 qd, held at its gravity pose: every joint
//            stuck (the active-set solver);
//   slide    Fc = 0.02, Fv = 0.8 and a torque that makes every joint slide;
//   dantzig  the stuck case with Bullet's btSolveDantzigLCP on the Delassus matrix.
#include <benchmark/benchmark.h>

#include <cmath>
#include <map>
#include <memory>
#include <sstream>
#include <string>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "engine/plant/bullet_plant.h"

namespace {

// A chain of n revolute joints, axes cycling z, y, x, links 0.1 m long, masses 1 kg tapering
// to 0.3 kg at the tip, diagonal CoM inertias off the joint axes.
std::string ChainUrdf(int n) {
  std::ostringstream os;
  os << "<?xml version=\"1.0\"?>\n<robot name=\"chain" << n << "\">\n<link name=\"base\"/>\n";
  const char* axes[3] = {"0 0 1", "0 1 0", "1 0 0"};
  std::string parent = "base";
  for (int i = 0; i < n; ++i) {
    const std::string child = "l" + std::to_string(i);
    const double m = 1.0 - 0.7 * i / std::max(1, n - 1);
    os << "<joint name=\"j" << i << "\" type=\"revolute\"><parent link=\"" << parent
       << "\"/><child link=\"" << child << "\"/><origin xyz=\"0 0 " << (i ? 0.1 : 0.0)
       << "\" rpy=\"0 0 0\"/><axis xyz=\"" << axes[i % 3]
       << "\"/><limit lower=\"-3\" upper=\"3\" effort=\"1000\" velocity=\"10\"/></joint>\n"
       << "<link name=\"" << child << "\"><inertial><origin xyz=\"0.01 0.005 0.05\"/><mass value=\""
       << m << "\"/><inertia ixx=\"" << 1e-3 * m << "\" ixy=\"0\" ixz=\"0\" iyy=\"" << 1.2e-3 * m
       << "\" iyz=\"0\" izz=\"" << 0.4e-3 * m << "\"/></inertial></link>\n";
    parent = child;
  }
  os << "</robot>\n";
  return os.str();
}

const armlab::ArmModel& Chain(int n) {
  static std::map<int, std::unique_ptr<armlab::ArmModel>> cache;
  auto& m = cache[n];
  if (!m) {
    m = std::make_unique<armlab::ArmModel>(
        armlab::LoadUrdfString(ChainUrdf(n), "chain" + std::to_string(n)));
    m->gravity = Eigen::Vector3d(0, 0, -9.81);
  }
  return *m;
}

Eigen::VectorXd Pose(int n, double phase) {
  Eigen::VectorXd q(n);
  for (int i = 0; i < n; ++i) q[i] = 0.3 * std::sin(0.7 * i + phase);
  return q;
}

void PerJoint(benchmark::State& state, int n) {
  state.counters["per_joint"] = benchmark::Counter(
      n, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

enum class Algo { kFk, kJacobian, kRnea, kMass, kCoriolis, kGravity, kAllTerms };

void Model(benchmark::State& state, Algo algo) {
  const int n = static_cast<int>(state.range(0));
  const armlab::ArmModel& model = Chain(n);
  armlab::ArmData data(model);
  const Eigen::VectorXd q = Pose(n, 0.0), qd = Pose(n, 1.0), qdd = Pose(n, 2.0);
  for (auto _ : state) {
    switch (algo) {
      case Algo::kFk:
        benchmark::DoNotOptimize(armlab::TipPose(model, data, q));
        break;
      case Algo::kJacobian:
        benchmark::DoNotOptimize(armlab::FrameJacobian(model, data, q));
        break;
      case Algo::kRnea:
        benchmark::DoNotOptimize(armlab::InverseDynamics(model, data, q, qd, qdd));
        break;
      case Algo::kMass:
        benchmark::DoNotOptimize(armlab::MassMatrix(model, data, q));
        break;
      case Algo::kCoriolis:
        benchmark::DoNotOptimize(armlab::CoriolisMatrix(model, data, q, qd));
        break;
      case Algo::kGravity:
        benchmark::DoNotOptimize(armlab::GravityTorques(model, data, q));
        break;
      case Algo::kAllTerms:
        armlab::ComputeAllTerms(model, data, q, qd);
        benchmark::DoNotOptimize(data.M.data());
        break;
    }
  }
  PerJoint(state, n);
}

enum class Friction { kNone, kStuck, kSlide, kStuckDantzig };

void Plant(benchmark::State& state, int n, Friction friction) {
  const armlab::ArmModel& model = Chain(n);
  armlab::PlantOptions options;
  options.integrator = armlab::Integrator::kRK4;
  if (friction == Friction::kStuckDantzig)
    options.friction_solver = armlab::FrictionSolver::kDantzig;
  armlab::BulletPlant plant(model, options);
  const Eigen::VectorXd q0 = Pose(n, 0.0);
  armlab::ArmData data(model);
  Eigen::VectorXd tau = armlab::GravityTorques(model, data, q0);
  if (friction == Friction::kSlide) {
    plant.SetFriction(Eigen::VectorXd::Constant(n, 0.02), Eigen::VectorXd::Constant(n, 0.8));
    tau += Eigen::VectorXd::Constant(n, 0.5);
  } else if (friction != Friction::kNone) {
    plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
    tau += Eigen::VectorXd::Constant(n, 0.05);
  }
  plant.Reset(q0);
  long k = 0;
  for (auto _ : state) {
    if (!plant.Step(tau) || ++k % 200 == 0) plant.Reset(q0);
    benchmark::DoNotOptimize(plant.state().q.data());
  }
  PerJoint(state, n);
}

void Chains(benchmark::internal::Benchmark* b) {
  for (int n : {6, 12, 24, 48, 96}) b->Arg(n);
  b->ArgName("n");
}

BENCHMARK_CAPTURE(Model, fk, Algo::kFk)->Name("Scaling/FK")->Apply(Chains);
BENCHMARK_CAPTURE(Model, jac, Algo::kJacobian)->Name("Scaling/Jacobian")->Apply(Chains);
BENCHMARK_CAPTURE(Model, rnea, Algo::kRnea)->Name("Scaling/RNEA")->Apply(Chains);
BENCHMARK_CAPTURE(Model, mass, Algo::kMass)->Name("Scaling/MassMatrix")->Apply(Chains);
BENCHMARK_CAPTURE(Model, cor, Algo::kCoriolis)->Name("Scaling/CoriolisMatrix")->Apply(Chains);
BENCHMARK_CAPTURE(Model, grav, Algo::kGravity)->Name("Scaling/Gravity")->Apply(Chains);
BENCHMARK_CAPTURE(Model, all, Algo::kAllTerms)->Name("Scaling/AllTerms")->Apply(Chains);

// Registered per n as "PlantFriction/n:N/<variant>": baseline (no friction), ours (stuck,
// active set), slide (sliding, active set), dantzig (stuck, Bullet's Dantzig).
void RegisterPlants() {
  for (int n : {6, 12, 24, 48, 96}) {
    const std::string group = "PlantFriction/n:" + std::to_string(n) + "/";
    for (const auto& [variant, f] : {std::pair<const char*, Friction>{"baseline", Friction::kNone},
                                     {"ours", Friction::kStuck},
                                     {"slide", Friction::kSlide},
                                     {"dantzig", Friction::kStuckDantzig}}) {
      const Friction fr = f;
      benchmark::RegisterBenchmark((group + variant).c_str(),
                                   [n, fr](benchmark::State& st) { Plant(st, n, fr); });
    }
  }
}
const bool registered = (RegisterPlants(), true);

}  // namespace
