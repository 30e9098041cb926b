// Compiled, with the control sources, under EIGEN_RUNTIME_NO_MALLOC and with assertions on:
// any Eigen heap allocation inside the guarded calls aborts the test.
#include <gtest/gtest.h>

#include <vector>

#include "control/controller.h"
#include "control/ik.h"
#include "control/trajectory.h"
#include "test_util.h"

namespace armlab::control {
namespace {

using testing::Arm;

TEST(NoAlloc, ControllerUpdate) {
  const int n = Arm().dof();
  const Eigen::VectorXd q0 = testing::SpiralSeed(Arm());
  Measured x{0, q0, Eigen::VectorXd::Constant(n, 0.1)};
  JointReference ref{q0 + Eigen::VectorXd::Constant(n, 0.01), Eigen::VectorXd::Constant(n, 0.2),
                     Eigen::VectorXd::Constant(n, -0.3)};
  for (const std::string set : {"default", "paper"}) {
    for (const auto& name : ControllerNames()) {
      auto c = MakeController(name, Arm(), set);
      for (auto& p : c->Params())
        if (p.name == "ndo_on") *p.value = 1;
      c->Reset(q0, x.qd);
      // Eigen aborts on any allocation between the two calls (EIGEN_RUNTIME_NO_MALLOC); the
      // commands must also be real ones: finite, and not all zero off the reference.
      bool finite = true;
      double norm = 0.0;
      Eigen::internal::set_is_malloc_allowed(false);
      for (int k = 0; k < 5; ++k) {
        x.t = k * 1e-3;
        const Eigen::VectorXd& tau = c->Update(x, ref, 1e-3);
        finite = finite && tau.allFinite();
        norm = tau.norm();
      }
      Eigen::internal::set_is_malloc_allowed(true);
      EXPECT_TRUE(finite) << name << " " << set;
      EXPECT_GT(norm, 0.0) << name << " " << set;
    }
  }
}

// Controller::SaveState / RestoreState (the session's snapshots, every 10 ms in the GUI loop):
// no allocation, and a restored controller gives the command the saved one gave, bit for bit.
TEST(NoAlloc, ControllerStateSaveAndRestore) {
  const int n = Arm().dof();
  const Eigen::VectorXd q0 = testing::SpiralSeed(Arm());
  Measured x{0, q0, Eigen::VectorXd::Constant(n, 0.1)};
  JointReference ref{q0 + Eigen::VectorXd::Constant(n, 0.01), Eigen::VectorXd::Constant(n, 0.2),
                     Eigen::VectorXd::Constant(n, -0.3)};
  for (const auto& name : ControllerNames()) {
    auto c = MakeController(name, Arm(), "default");
    for (auto& p : c->Params())
      if (p.name == "ndo_on") *p.value = 1;
    c->Reset(q0, x.qd);
    for (int k = 0; k < 3; ++k) c->Update(x, ref, 1e-3);
    std::vector<double> state(c->StateSize());
    Eigen::internal::set_is_malloc_allowed(false);
    c->SaveState(state.data());
    Eigen::internal::set_is_malloc_allowed(true);
    x.t = 3e-3;
    const Eigen::VectorXd first = c->Update(x, ref, 1e-3);
    c->Update(x, ref, 1e-3);  // moves the state on
    Eigen::internal::set_is_malloc_allowed(false);
    const bool restored = c->RestoreState(state.data(), state.size());
    const bool wrong_size = c->RestoreState(state.data(), state.size() - 1);
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_TRUE(restored) << name;
    EXPECT_FALSE(wrong_size) << name;
    const Eigen::VectorXd again = c->Update(x, ref, 1e-3);
    EXPECT_EQ(again, first) << name;
    EXPECT_GT(first.norm(), 0.0) << name;
  }
}

TEST(NoAlloc, IkSolveAndReference) {
  IkOptions o = testing::SpiralIk();
  o.restarts = 2;
  IkSolver s(Arm());
  IkReference gen(Arm(), o);
  SpiralPath path;
  CartesianState x;
  path.Evaluate(0.2, &x);
  const Eigen::VectorXd seed = testing::SpiralSeed(Arm());
  s.Solve(x.pose, seed, o);
  gen.Reset(seed);
  gen.Update(x);
  Eigen::internal::set_is_malloc_allowed(false);
  for (auto type : {IkSolverType::kDls, IkSolverType::kIgdik, IkSolverType::kGradNorm}) {
    o.solver = type;
    o.max_iterations = 50;
    s.Solve(x.pose, seed, o);
  }
  path.Evaluate(0.201, &x);
  gen.Update(x);
  Eigen::internal::set_is_malloc_allowed(true);
  EXPECT_TRUE(gen.ik_result().converged());
}

}  // namespace
}  // namespace armlab::control
