// URDF loader: any text gives a model or a ModelError; a model is finite (D14) with a finite
// mass matrix and gravity torques at q = 0.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  try {
    const armlab::ArmModel m = armlab::LoadUrdfString(xml, "fuzz.urdf");
    if (m.dof() < 1 || m.dof() > 10000) return 0;
    armlab::ArmData d(m);
    const Eigen::VectorXd q = Eigen::VectorXd::Zero(m.dof());
    if (!armlab::MassMatrix(m, d, q).allFinite()) std::abort();
    if (!armlab::GravityTorques(m, d, q).allFinite()) std::abort();
  } catch (const armlab::ModelError&) {
  }
  return 0;
}
