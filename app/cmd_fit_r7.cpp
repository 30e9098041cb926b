// `armlab fit-r7`: fits the relation between the paper's D-H chain and the real robot's right
// arm (see engine/r7_mapping.h) and prints the constants that engine/r7_mapping.cpp holds.
#include <Eigen/Cholesky>
#include <iomanip>
#include <iostream>
#include <random>

#include "app/command.h"
#include "engine/model/dynamics.h"
#include "engine/model/r7_fit.h"

namespace armlab::app {
namespace {

struct FitOptions {
  std::string urdf;
  std::string dh_urdf;
  int restarts = 8;
  unsigned seed = 1;
};

int RunFit(const FitOptions& o) {
  const ArmModel dh = LoadUrdf(o.dh_urdf);
  const ArmModel real = LoadUrdf(o.urdf, LoadOptions{"body_link", "r_wrist_center"});
  if (real.dof() != 6) throw InputError(o.urdf + ": body_link -> r_wrist_center is not 6 joints");
  const R7Mapping m = FitR7Mapping(dh, real, o.restarts, o.seed);
  const Eigen::Quaterniond qb(m.base.linear()), qt(m.tool.linear());
  std::cout << std::setprecision(17);
  std::cout << "// fitted by: armlab fit-r7 --urdf " << o.urdf << "\n";
  std::cout << "sign = {";
  for (int j = 0; j < 6; ++j) std::cout << (j ? ", " : "") << m.sign[static_cast<size_t>(j)];
  std::cout << "}\noffset = {";
  for (int j = 0; j < 6; ++j) std::cout << (j ? ", " : "") << m.offset[static_cast<size_t>(j)];
  std::cout << "}\nbase translation = {" << m.base.translation().x() << ", "
            << m.base.translation().y() << ", " << m.base.translation().z() << "}\n"
            << "base quaternion (w x y z) = {" << qb.w() << ", " << qb.x() << ", " << qb.y() << ", "
            << qb.z() << "}\n"
            << "tool translation = {" << m.tool.translation().x() << ", "
            << m.tool.translation().y() << ", " << m.tool.translation().z() << "}\n"
            << "tool quaternion (w x y z) = {" << qt.w() << ", " << qt.x() << ", " << qt.y() << ", "
            << qt.z() << "}\n";
  std::cout << std::setprecision(4) << "residual RMS: " << m.residual_m * 1e3 << " mm, "
            << m.residual_rad * 180.0 / M_PI << " deg\n"
            << "gravity in D-H frame 0: (" << m.Gravity().transpose() << ") m/s^2\n";
  return 0;
}

Registrar reg([](CLI::App& root) {
  auto o = std::make_shared<FitOptions>();
  auto* sub = root.add_subcommand(
      "fit-r7",
      "Fit the paper's D-H chain to the real robot's URDF (base/tool transforms, "
      "joint signs and offsets) and print the constants");
  sub->add_option("--urdf", o->urdf, "the real robot's noid.urdf")->required();
  sub->add_option("--dh-urdf", o->dh_urdf, "the D-H asset")->default_val(AssetPath("r7f_arm.urdf"));
  sub->add_option("--restarts", o->restarts, "random restarts per sign pattern")
      ->default_val(8)
      ->check(CLI::Range(1, 10000));
  sub->add_option("--seed", o->seed, "random seed")
      ->default_val(1)
      ->check(WholeNumber(0, UINT32_MAX));
  sub->callback([o] { SetExitCode(RunFit(*o)); });
});

}  // namespace
}  // namespace armlab::app
