// The lumped disturbance the observer estimates (rho_lumped), through the session API.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "app/lab/session.h"
#include "engine/model/dynamics.h"

namespace {

TEST(NdoSession, RhoLumpedIsTheNominalResidual) {
  armlab::sim::Session s(armlab::sim::LoadScenario(
      std::string(ARMLAB_SOURCE_DIR) + "/assets/scenarios/paper_spiral.json", {"duration_s=1"}));
  s.RunToEnd();
  ASSERT_EQ(s.status(), armlab::sim::Session::Status::kFinished) << s.message();
  const auto& L = s.layout();
  const int n = s.dof();
  armlab::ArmData data(s.nominal_model());
  Eigen::VectorXd q(n), q1(n), qd(n), qd1(n), tau(n), lum(n);
  const double dt = s.reference().dt;
  double worst = 0, scale = 0;
  for (size_t k = 0; k + 1 < s.log().rows(); ++k) {
    const double* row = s.log().Row(k);
    const double* next = s.log().Row(k + 1);
    for (int j = 0; j < n; ++j) {
      q[j] = row[L.q + j];
      qd[j] = row[L.qd + j];
      qd1[j] = next[L.qd + j];
      q1[j] = next[L.q + j];
      tau[j] = row[L.tau + j];
      lum[j] = row[L.rho_lumped + j];
    }
    const Eigen::VectorXd qdd = (qd1 - qd) / dt;
    const Eigen::VectorXd q_mid = 0.5 * (q + q1), qd_mid = 0.5 * (qd + qd1);
    const Eigen::VectorXd d =
        armlab::InverseDynamics(s.nominal_model(), data, q_mid, qd_mid, qdd) - tau;
    worst = std::max(worst, (d - lum).cwiseAbs().maxCoeff());
    scale = std::max(scale, lum.cwiseAbs().maxCoeff());
  }
  std::printf("max |rho_lumped - nominal residual| %.3g N m (max |rho_lumped| %.3g)\n", worst,
              scale);
  EXPECT_LT(worst, 1e-4 * scale);
}

}  // namespace
