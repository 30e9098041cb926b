// Step() on the real-time path allocates nothing: malloc is interposed (glibc allows replacing
// it) and counted around 1000 steps with every plant-side effect on. Skipped under ASan, which
// owns malloc itself.
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstddef>

#include "engine/plant/bullet_plant.h"
#include "plant_test_util.h"

#if defined(__SANITIZE_ADDRESS__)
#define ARMLAB_HAVE_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ARMLAB_HAVE_ASAN 1
#endif
#endif

#ifndef ARMLAB_HAVE_ASAN
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
}  // namespace

extern "C" {
void* __libc_malloc(size_t size);
void* __libc_calloc(size_t count, size_t size);
void* __libc_realloc(void* ptr, size_t size);
void __libc_free(void* ptr);

void* malloc(size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(size);
}
void* calloc(size_t count, size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_realloc(ptr, size);
}
void free(void* ptr) { __libc_free(ptr); }
}
#endif

namespace armlab {
namespace {

TEST(PlantRealTime, StepAllocatesNothing) {
#ifdef ARMLAB_HAVE_ASAN
  GTEST_SKIP() << "malloc belongs to AddressSanitizer in this build";
#else
  const ArmModel model = test::AssetModel();
  const int n = model.dof();
  // The counter sees heap allocations at all (an Eigen vector here).
  g_counting = true;
  {
    Eigen::VectorXd probe = Eigen::VectorXd::Zero(n + 100);
    EXPECT_EQ(probe.sum(), 0.0);
  }
  g_counting = false;
  ASSERT_GE(g_allocations.load(), 1);
  for (Integrator integrator : {Integrator::kRK4, Integrator::kSemiImplicitEuler}) {
    for (CoulombModel coulomb : {CoulombModel::kStickSlip, CoulombModel::kExplicit}) {
      PlantOptions o;
      o.integrator = integrator;
      o.coulomb = coulomb;
      o.substeps = 2;
      o.joint_limits = true;
      o.torque_limits = true;
      BulletPlant plant(model, o);
      plant.SetFriction(Eigen::VectorXd::Constant(n, 2.0), Eigen::VectorXd::Constant(n, 0.8));
      const Eigen::VectorXd q0 = 0.5 * (model.LowerLimits() + model.UpperLimits());
      plant.Reset(q0);
      Eigen::VectorXd tau = Eigen::VectorXd::Constant(n, 3.0);
      Eigen::VectorXd tau_d = Eigen::VectorXd::Zero(n);
      const Eigen::Vector3d force(0.0, 0.0, -10.0);
      for (int k = 0; k < 10; ++k) plant.Step(tau);  // warm-up
      g_allocations = 0;
      g_counting = true;
      for (int k = 0; k < 1000; ++k) {
        tau_d.setConstant(0.8 * std::sin(1e-3 * k));
        plant.SetJointDisturbance(tau_d);
        if (k == 500) plant.SetFrameWrench(-1, force);
        tau[k % n] = (k % 3 == 0) ? -3.0 : 3.0;
        plant.Step(tau);
      }
      g_counting = false;
      EXPECT_EQ(g_allocations.load(), 0)
          << IntegratorName(integrator) << (coulomb == CoulombModel::kExplicit ? " explicit" : "");
      EXPECT_FALSE(plant.diverged()) << plant.state().divergence_reason;
    }
  }
#endif
}

}  // namespace
}  // namespace armlab
