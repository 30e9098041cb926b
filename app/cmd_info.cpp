// `armlab info`: prints the chain of a URDF (joints, axes, limits, masses) and M, G at q = 0.
#include <iomanip>
#include <iostream>

#include "app/command.h"
#include "engine/model/dynamics.h"
#include "engine/model/model.h"
#include "engine/model/r7_mapping.h"

namespace armlab::app {
namespace {

const char* TypeName(JointType t) {
  switch (t) {
    case JointType::kRevolute:
      return "revolute";
    case JointType::kContinuous:
      return "continuous";
    case JointType::kPrismatic:
      return "prismatic";
  }
  return "?";
}

struct InfoOptions {
  std::string urdf;
  std::string base, tip;
  std::string gravity = "file";
};

int RunInfo(const InfoOptions& o) {
  ArmModel model = LoadUrdf(o.urdf, LoadOptions{o.base, o.tip});
  if (o.gravity == "-z0") model.gravity = R7Mapping::NaiveGravity();
  std::cout << "model " << model.source << "\n"
            << "chain " << model.base_link << " -> " << model.tip_link << " (" << model.dof()
            << " joints)\n";
  for (const auto& note : model.notes) std::cout << "note: " << note << "\n";
  std::cout << std::left << std::setw(4) << "#" << std::setw(22) << "joint" << std::setw(11)
            << "type" << std::setw(28) << "axis (joint frame)" << std::setw(24)
            << "limits [rad or m]" << std::setw(10) << "vel" << std::setw(10) << "mass kg"
            << "body\n";
  std::cout << std::fixed;
  double total = 0.0;
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints[static_cast<size_t>(i)];
    const Body& b = model.bodies[static_cast<size_t>(i)];
    std::ostringstream axis, lim;
    axis << std::setprecision(4) << "(" << j.axis.x() << ", " << j.axis.y() << ", " << j.axis.z()
         << ")";
    if (j.limits.has_position) {
      lim << std::setprecision(4) << "[" << j.limits.lower << ", " << j.limits.upper << "]";
    } else {
      lim << "none";
    }
    std::cout << std::setw(4) << i + 1 << std::setw(22) << j.name << std::setw(11)
              << TypeName(j.type) << std::setw(28) << axis.str() << std::setw(24) << lim.str()
              << std::setw(10) << std::setprecision(3) << j.limits.velocity << std::setw(10)
              << std::setprecision(4) << b.mass << b.name << "\n";
    total += b.mass;
  }
  std::cout << std::setprecision(4) << "total moving mass " << total << " kg; gravity ("
            << model.gravity.transpose() << ") m/s^2 in the base frame\n";
  ArmData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
  const Eigen::Isometry3d& tip = TipPose(model, data, q);
  Eigen::IOFormat fmt(6, 0, " ", "\n", "  ", "");
  std::cout << "tip at q = 0: position (" << tip.translation().transpose() << ") m\n";
  std::cout << std::scientific << std::setprecision(4);
  // The whole matrix up to 12 joints; a long chain's n x n numbers (25 M for 5000 joints) would
  // be the command's whole time: its diagonal then.
  const Eigen::MatrixXd& M = MassMatrix(model, data, q);
  if (model.dof() <= 12) {
    std::cout << "M(0) [kg m^2]:\n" << M.format(fmt) << "\n";
  } else {
    std::cout << "M(0) [kg m^2], " << model.dof() << " x " << model.dof()
              << ", its diagonal (the whole matrix is printed up to 12 joints):\n"
              << M.diagonal().transpose().format(fmt) << "\n";
  }
  std::cout << "G(0) [N m]:\n" << GravityTorques(model, data, q).transpose().format(fmt) << "\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<InfoOptions>();
  auto* sub = root.add_subcommand("info",
                                  "Print a URDF chain (joints, axes, limits, masses) and "
                                  "M, G at q = 0");
  AddChainOptions(sub, &o->urdf, &o->base, &o->tip);
  sub->add_option("--gravity", o->gravity,
                  "file: the URDF's <gravity> (the asset's is derived from the real robot), "
                  "else (0,0,-9.81); -z0: the naive reading (0,0,-9.81)")
      ->check(CLI::IsMember({"file", "-z0"}));
  sub->callback([o] { SetExitCode(RunInfo(*o)); });
});

}  // namespace
}  // namespace armlab::app
