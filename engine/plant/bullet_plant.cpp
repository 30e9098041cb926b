// Bullet plant: btMultiBody built from an ArmModel, stepped directly (no btMultiBodyDynamicsWorld:
// the arm has no contacts, so the world would only add collision detection and, for Bullet's
// RK4 flag, per-step allocations).
//
// Frames. A Bullet link frame sits at the body's centre of mass with its axes along the principal
// axes of the CoM inertia (Bullet stores a diagonal inertia). For body i with CoM c and CoM
// inertia I = R diag(I1, I2, I3) R^T (body-frame axes, det R = +1) the link frame in the body
// frame is L = [R, c]. The joint pivot is the body frame's origin, so in Bullet's terms
//   thisPivotToThisComOffset   = R^T c                  (link frame)
//   jointAxis                  = R^T axis               (link frame)
//   parentComToThisPivotOffset = L_parent^-1 * origin.t  (parent link frame; base: origin.t)
//   rotParentToThis            = (R_parent^T origin.R R)^T
#include "engine/plant/bullet_plant.h"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLink.h>
#include <BulletDynamics/MLCPSolvers/btDantzigLCP.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "engine/model/dynamics.h"

namespace armlab {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

btVector3 ToBt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }

Eigen::Vector3d FromBt(const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); }

Eigen::Isometry3d FromBt(const btTransform& T) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  const btMatrix3x3& B = T.getBasis();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out.linear()(r, c) = B[r][c];
  }
  out.translation() = FromBt(T.getOrigin());
  return out;
}

// Principal axes of a symmetric CoM inertia: I = R diag(d) R^T with det R = +1.
void PrincipalAxes(const Eigen::Matrix3d& I, Eigen::Matrix3d& R, Eigen::Vector3d& d) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (I + I.transpose()));
  R = es.eigenvectors();
  d = es.eigenvalues();
  if (R.determinant() < 0.0) R.col(2) = -R.col(2);
}

struct Wrench {
  bool active = false;
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // base frame
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // base frame
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   // body frame
};

double Sign(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

// A joint's state in the friction/stop impulse problem.
enum : signed char {
  kFixed,  // lo = hi: P = lo (no Coulomb friction, no stop)
  kLow,    // P = lo, v+ >= 0 (sliding forward)
  kHigh,   // P = hi, v+ <= 0 (sliding backward)
  kStuck,  // v+ = 0, lo <= P <= hi
};

}  // namespace

const char* IntegratorName(Integrator integrator) {
  switch (integrator) {
    case Integrator::kSemiImplicitEuler:
      return "euler";
    case Integrator::kRK4:
      return "rk4";
    case Integrator::kBulletWorldRK4:
      return "bullet-rk4";
  }
  return "?";
}

bool ParseIntegrator(const std::string& name, Integrator* integrator) {
  if (name == "rk4") {
    *integrator = Integrator::kRK4;
  } else if (name == "euler") {
    *integrator = Integrator::kSemiImplicitEuler;
  } else if (name == "bullet-rk4") {
    *integrator = Integrator::kBulletWorldRK4;
  } else {
    return false;
  }
  return true;
}

struct BulletPlant::Impl {
  ArmModel model;
  PlantOptions opt;
  int n = 0;

  std::unique_ptr<btMultiBody> mb;
  // Only for Integrator::kBulletWorldRK4 (declared after mb: destroyed before it).
  std::unique_ptr<btDefaultCollisionConfiguration> collision_config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  btVector3 gravity;
  btAlignedObjectArray<btScalar> scratch_r, scratch_r2, unit_force, delta_out;
  btAlignedObjectArray<btVector3> scratch_v, scratch_v2, local_origin;
  btAlignedObjectArray<btMatrix3x3> scratch_m;
  btAlignedObjectArray<btQuaternion> world_to_local;

  std::vector<Eigen::Isometry3d> link_in_body;  // Bullet link frame in the body frame
  std::vector<btVector3> pivot_in_link;         // body-frame origin in the link frame
  std::vector<btVector3> axis_in_link;
  std::vector<bool> prismatic;
  std::vector<Wrench> wrenches;
  bool any_wrench = false;

  PlantState s;
  Eigen::VectorXd fc, fv, torque_limit, lower, upper, tau_d_held;

  // Step work space (sized once).
  Eigen::VectorXd q0, v0, u, u_free, a0, v_free, v_plus, q, v, qs, vs, acc, kq1, kq2, kq3, kq4, kv1,
      kv2, kv3, kv4;
  Eigen::VectorXd ext_sub, fric_sub, fric_imp, lim_sub, sum_ext, sum_fric, sum_lim;
  Eigen::VectorXd w, P, lo, hi, vtmp, fv_implicit, b, rf;
  Eigen::MatrixXd A, K, Kf, W, eye;
  Eigen::LLT<Eigen::MatrixXd> llt;
  std::vector<signed char> state;  // per joint, kept between substeps (warm start)
  std::vector<int> idx, flip;
  std::unique_ptr<ArmData> md;  // the model's kinematics and M at the substep start
  bool md_at_state = false;     // md holds ForwardKinematics at s.q (Kinematics(), shared)
  // Bullet's Dantzig solver: row-major copies (it permutes them) and its scratch memory.
  std::vector<btScalar> dz_A, dz_b, dz_x, dz_w, dz_lo, dz_hi;
  btDantzigScratchMemory dz_scratch;

  Impl(const ArmModel& m, const PlantOptions& o) : model(m), opt(o), n(m.dof()) {
    if (n == 0) throw ModelError(model.source + ": the chain has no movable joint to simulate");
    if (static_cast<int>(model.bodies.size()) != n) {
      throw ModelError(model.source + ": bodies and joints differ in number");
    }
    CheckOptions(opt);
    Build();
    Allocate();
    Reset(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n));
  }

  static void CheckOptions(const PlantOptions& o) {
    if (!(o.dt > 0.0) || !std::isfinite(o.dt)) {
      throw std::invalid_argument("plant: dt must be a positive number of seconds");
    }
    if (o.substeps < 1) throw std::invalid_argument("plant: substeps must be at least 1");
    if (!(o.max_speed > 0.0)) throw std::invalid_argument("plant: max_speed must be positive");
  }

  void Build() {
    const double base_mass = model.base.mass > 0.0 ? model.base.mass : 1.0;
    mb = std::make_unique<btMultiBody>(n, base_mass, btVector3(1, 1, 1), /*fixedBase=*/true,
                                       /*canSleep=*/false);
    mb->setBasePos(btVector3(0, 0, 0));
    mb->setWorldToBaseRot(btQuaternion(0, 0, 0, 1));
    link_in_body.assign(n, Eigen::Isometry3d::Identity());
    pivot_in_link.resize(n);
    axis_in_link.resize(n);
    prismatic.assign(n, false);
    for (int i = 0; i < n; ++i) {
      const Body& body = model.bodies[i];
      const Joint& joint = model.joints[i];
      Eigen::Matrix3d R;
      Eigen::Vector3d d;
      PrincipalAxes(body.inertia, R, d);
      link_in_body[i].linear() = R;
      link_in_body[i].translation() = body.com;
      const Eigen::Isometry3d parent_link =
          i == 0 ? Eigen::Isometry3d::Identity() : link_in_body[i - 1];
      // Joint frame (= body frame at q = 0) in the parent's link frame.
      const Eigen::Isometry3d joint_in_parent = parent_link.inverse() * joint.origin;
      const Eigen::Matrix3d R_parent_this = joint_in_parent.linear() * R;
      const Eigen::Quaterniond rot_parent_to_this(R_parent_this.transpose());
      const btQuaternion rot(rot_parent_to_this.x(), rot_parent_to_this.y(), rot_parent_to_this.z(),
                             rot_parent_to_this.w());
      const btVector3 e = ToBt(joint_in_parent.translation());
      const btVector3 com_from_pivot = ToBt(R.transpose() * body.com);
      const btVector3 axis = ToBt(R.transpose() * joint.axis.normalized());
      pivot_in_link[i] = -com_from_pivot;
      axis_in_link[i] = axis;
      if (joint.type == JointType::kPrismatic) {
        prismatic[i] = true;
        mb->setupPrismatic(i, body.mass, ToBt(d), i - 1, rot, axis, e, com_from_pivot, true);
      } else {
        mb->setupRevolute(i, body.mass, ToBt(d), i - 1, rot, axis, e, com_from_pivot, true);
      }
      mb->getLink(i).m_jointDamping = 0;
      mb->getLink(i).m_jointFriction = 0;
    }
    mb->finalizeMultiDof();
    mb->setCanSleep(false);
    mb->setHasSelfCollision(false);
    mb->setLinearDamping(0);
    mb->setAngularDamping(0);
    mb->setUseGyroTerm(true);
    // Bullet clamps every coordinate velocity to this; our own divergence check is max_speed.
    mb->setMaxCoordinateVelocity(1e30);
    mb->setMaxAppliedImpulse(1e30);
    gravity = ToBt(model.gravity);
  }

  void Allocate() {
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
    for (Eigen::VectorXd* vec :
         {&q0,      &v0,       &u,           &u_free, &a0,      &v_free,    &v_plus,   &q,
          &v,       &qs,       &vs,          &acc,    &kq1,     &kq2,       &kq3,      &kq4,
          &kv1,     &kv2,      &kv3,         &kv4,    &ext_sub, &fric_sub,  &fric_imp, &lim_sub,
          &sum_ext, &sum_fric, &sum_lim,     &w,      &P,       &lo,        &hi,       &vtmp,
          &b,       &rf,       &fv_implicit, &fc,     &fv,      &tau_d_held}) {
      *vec = zero;
    }
    A = K = Kf = W = Eigen::MatrixXd::Zero(n, n);
    eye = Eigen::MatrixXd::Identity(n, n);
    llt.compute(eye);
    state.assign(n, kStuck);
    idx.assign(n, 0);
    flip.assign(n, 0);
    md = std::make_unique<ArmData>(model);
    const size_t un = static_cast<size_t>(n);
    dz_A.assign(un * un, 0.0);
    for (auto* vec : {&dz_b, &dz_x, &dz_w, &dz_lo, &dz_hi}) vec->assign(un, 0.0);
    torque_limit = model.EffortLimits();
    lower = model.LowerLimits();
    upper = model.UpperLimits();
    wrenches.assign(n, Wrench{});
    unit_force.resize(6 + n);
    delta_out.resize(6 + n);
    world_to_local.resize(n + 1);
    local_origin.resize(n + 1);

    s.q = s.qd = s.tau_cmd = s.tau = s.friction = s.tau_d = s.tau_ext = s.rho = s.tau_limit = zero;
    s.saturated = s.at_limit = Eigen::VectorXi::Zero(n);
    // Warm the scratch arrays so that the first Step does not grow them.
    Accel(q0, v0, u, acc);
    ComputeInverseInertia(q0);
    mb->forwardKinematics(world_to_local, local_origin);
  }

  void Reset(const Eigen::VectorXd& q_init, const Eigen::VectorXd& qd_init) {
    if (q_init.size() != n || qd_init.size() != n) {
      throw std::invalid_argument("plant: Reset expects q0 and qd0 of size " + std::to_string(n));
    }
    s.t = 0.0;
    s.steps = 0;
    s.q = q_init;
    s.qd = qd_init;
    for (Eigen::VectorXd* vec :
         {&s.tau_cmd, &s.tau, &s.friction, &s.tau_ext, &s.rho, &s.tau_limit}) {
      vec->setZero();
    }
    s.tau_d = tau_d_held;
    s.rho = tau_d_held;
    s.saturated.setZero();
    s.at_limit.setZero();
    s.any_saturated = s.any_at_limit = false;
    s.diverged = false;
    s.divergence_reason = "";
    md_at_state = false;
    P.setZero();
    std::fill(state.begin(), state.end(), kStuck);
  }

  void SetBulletState(const Eigen::VectorXd& qq, const Eigen::VectorXd& vv) {
    for (int i = 0; i < n; ++i) {
      mb->setJointPos(i, qq[i]);
      mb->setJointVel(i, vv[i]);
    }
  }

  void ApplyForces(const Eigen::VectorXd& tau) {
    mb->clearForcesAndTorques();
    for (int i = 0; i < n; ++i) {
      mb->addLinkForce(i, gravity * mb->getLinkMass(i));
      mb->addJointTorque(i, tau[i]);
    }
  }

  // Bullet's articulated-body forward dynamics: out = M^-1 (tau - C qd - G).
  void Accel(const Eigen::VectorXd& qq, const Eigen::VectorXd& vv, const Eigen::VectorXd& tau,
             Eigen::VectorXd& out) {
    SetBulletState(qq, vv);
    ApplyForces(tau);
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0, scratch_r, scratch_v, scratch_m,
                                                             false, false, false);
    const btScalar* qdd = &scratch_r[n] + 6;
    for (int i = 0; i < n; ++i) out[i] = qdd[i];
  }

  // A = M(q)^-1 from Bullet's unit-impulse responses (calcAccelerationDeltasMultiDof), using the
  // articulated inertias cached by the last computeAccelerations call at this q.
  void InverseInertiaFromCache() {
    for (int k = 0; k < 6 + n; ++k) unit_force[k] = 0;
    for (int j = 0; j < n; ++j) {
      unit_force[6 + j] = 1;
      mb->calcAccelerationDeltasMultiDof(&unit_force[0], &delta_out[0], scratch_r2, scratch_v2);
      unit_force[6 + j] = 0;
      for (int i = 0; i < n; ++i) A(i, j) = delta_out[6 + i];
    }
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < i; ++j) A(i, j) = A(j, i) = 0.5 * (A(i, j) + A(j, i));
    }
  }

  void ComputeInverseInertia(const Eigen::VectorXd& qq) {
    vtmp.setZero();
    SetBulletState(qq, vtmp);
    mb->clearForcesAndTorques();
    mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(0, scratch_r, scratch_v, scratch_m,
                                                             false, false, false);
    InverseInertiaFromCache();
  }

  // J(q)^T F of every active wrench, on the model's kinematics at q (md, ForwardKinematics
  // done by the caller; equal to Bullet's link poses to 1.3e-15, tests/plant).
  void WrenchTorques(Eigen::VectorXd& out) {
    out.setZero();
    if (!any_wrench) return;
    for (int bi = 0; bi < n; ++bi) {
      const Wrench& wr = wrenches[bi];
      if (!wr.active) continue;
      const Eigen::Vector3d p = md->oMb[static_cast<size_t>(bi)] * wr.point;  // base frame
      const Eigen::Vector3d m = wr.torque + p.cross(wr.force);  // moment about the base origin
      for (int j = 0; j <= bi; ++j) {
        out[j] += md->S.col(j).head<3>().dot(m) + md->S.col(j).tail<3>().dot(wr.force);
      }
    }
  }

  // Bullet's step: v += h qdd(q, v, u), then q += h v. When Impulses() ran, its v+ is that
  // velocity already (qdd is affine in the torque), so only the positions are stepped.
  void EulerSubstep(double h, bool have_v_plus) {
    if (have_v_plus) {
      SetBulletState(q, v_plus);
    } else {
      SetBulletState(q, v);
      ApplyForces(u);
      mb->computeAccelerationsArticulatedBodyAlgorithmMultiDof(h, scratch_r, scratch_v, scratch_m,
                                                               false, false, false);
    }
    mb->stepPositionsMultiDof(h);
    for (int i = 0; i < n; ++i) {
      q[i] = mb->getJointPos(i);
      v[i] = mb->getJointVel(i);
    }
  }

  // Bullet's own RK4 (btMultiBody::useRK4Integration) inside btMultiBodyDynamicsWorld's step.
  // Bullet allocates inside this path on every step.
  void BulletWorldSubstep(double h) {
    if (!world) {
      collision_config = std::make_unique<btDefaultCollisionConfiguration>();
      dispatcher = std::make_unique<btCollisionDispatcher>(collision_config.get());
      broadphase = std::make_unique<btDbvtBroadphase>();
      solver = std::make_unique<btMultiBodyConstraintSolver>();
      world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(),
                                                         solver.get(), collision_config.get());
      world->addMultiBody(mb.get());
      mb->useRK4Integration(true);
    }
    world->setGravity(gravity);
    SetBulletState(q, v);
    mb->clearForcesAndTorques();
    for (int i = 0; i < n; ++i) mb->addJointTorque(i, u[i]);
    world->stepSimulation(h, 0, h);
    for (int i = 0; i < n; ++i) {
      q[i] = mb->getJointPos(i);
      v[i] = mb->getJointVel(i);
    }
  }

  // have_v_plus: Impulses() solved (M + h Fv) v+ = M (v + h a0) + P, so the first stage's
  // acceleration with the impulse torques in u is (v+ - v) / h (qdd is affine in the torque).
  void Rk4Substep(double h, bool have_v_plus) {
    q0 = q;
    v0 = v;
    kq1 = v0;
    if (have_v_plus) {
      kv1 = (v_plus - v0) / h;
    } else {
      Accel(q0, v0, u, kv1);
    }
    qs = q0 + 0.5 * h * kq1;
    vs = v0 + 0.5 * h * kv1;
    kq2 = vs;
    Accel(qs, vs, u, kv2);
    qs = q0 + 0.5 * h * kq2;
    vs = v0 + 0.5 * h * kv2;
    kq3 = vs;
    Accel(qs, vs, u, kv3);
    qs = q0 + h * kq3;
    vs = v0 + h * kv3;
    kq4 = vs;
    Accel(qs, vs, u, kv4);
    q = q0 + (h / 6.0) * (kq1 + 2.0 * kq2 + 2.0 * kq3 + kq4);
    v = v0 + (h / 6.0) * (kv1 + 2.0 * kv2 + 2.0 * kv3 + kv4);
  }

  // Friction and stop torques of one substep, held constant over it. At the substep start
  // (q0, v0) the free velocity v_free = v0 + h M^-1 (u - C v0 - G) is predicted, then
  //   (M + h Fv) v+ = M v_free + P,  P_j in [lo_j, hi_j] with complementarity on v+_j
  // (backward-Euler viscous friction, set-valued Coulomb friction, inelastic stops on joints that
  // start the substep on a stop) is solved, and F = Fv v+ - P_friction / h,
  // tau_limit = P_stop / h. With Euler this is exactly the velocity-level scheme of Bullet's
  // constraint solver; with RK4 a sticking joint gets exactly zero net load.
  // M is the CRBA of the model at q (Bullet's btMultiBody has no mass matrix; the two agree to
  // 2e-15, tests/plant), on the kinematics md already holds for this q.
  // Returns false when nothing is active (F = tau_limit = 0, v+ not computed).
  bool Impulses(double h, const Eigen::VectorXd& u_nofric, Eigen::VectorXd& fric_implicit,
                Eigen::VectorXd& limit_torque, bool have_kinematics) {
    fric_implicit.setZero();
    limit_torque.setZero();
    const bool stick_slip = opt.coulomb == CoulombModel::kStickSlip;
    bool any_bound = false;
    bool any_viscous = false;
    for (int j = 0; j < n; ++j) {
      fv_implicit[j] = stick_slip ? fv[j] : 0.0;
      any_viscous = any_viscous || fv_implicit[j] > 0.0;
      const double c = stick_slip ? fc[j] * h : 0.0;
      lo[j] = -c;
      hi[j] = c;
      if (opt.joint_limits) {
        if (q[j] >= upper[j]) {
          lo[j] = -kInf;  // the stop pushes back
        } else if (q[j] <= lower[j]) {
          hi[j] = kInf;
        }
      }
      any_bound = any_bound || lo[j] < hi[j];
    }
    if (!any_bound && !any_viscous) return false;

    Accel(q, v, u_nofric, a0);
    if (!have_kinematics) ForwardKinematics(model, *md, q);
    K = MassMatrixFromKinematics(model, *md);
    v_free = v + h * a0;
    b.noalias() = K * v_free;  // M v_free
    for (int j = 0; j < n; ++j) K(j, j) += h * fv_implicit[j];
    bool solved = false;
    if (!any_bound) {
      for (int j = 0; j < n; ++j) state[j] = kFixed;
      solved = SolveActiveSet(0);
    } else if (opt.friction_solver == FrictionSolver::kActiveSet) {
      solved = SolveActiveSet(3 * n + 10);
    }
    if (!solved) SolveDantzig();
    for (int j = 0; j < n; ++j) {
      const double c = stick_slip ? fc[j] * h : 0.0;
      const double p_friction = std::clamp(P[j], -c, c);
      fric_implicit[j] = fv_implicit[j] * v_plus[j] - p_friction / h;
      limit_torque[j] = (P[j] - p_friction) / h;
    }
    return true;
  }

  // After the substep: a joint that crossed a stop is put on it and its outward speed removed
  // (the impact); from the next substep on the stop acts through Impulses().
  void ClampToStops() {
    for (int j = 0; j < n; ++j) {
      s.at_limit[j] = 0;
      if (!opt.joint_limits) continue;
      if (q[j] >= upper[j]) {
        q[j] = upper[j];
        v[j] = std::min(v[j], 0.0);
        s.at_limit[j] = 1;
      } else if (q[j] <= lower[j]) {
        q[j] = lower[j];
        v[j] = std::max(v[j], 0.0);
        s.at_limit[j] = 1;
      }
    }
  }

  // K v+ = b + P with per-joint complementarity: v+_j > 0 -> P_j = lo_j, v+_j < 0 -> P_j = hi_j,
  // v+_j = 0 -> P_j in [lo_j, hi_j]. Primal active-set (block principal pivoting) on the
  // joints' states, warm-started from the previous substep: with the states known, the sliding
  // and free joints F solve K_FF v_F = b_F + P_F (one Cholesky of K_FF), the stuck ones S have
  // v_S = 0 and P_S = K_SF v_F - b_S; a state that violates its condition is switched and the
  // solve repeated (all violators for the first passes, then the last one, Murty's rule, which
  // terminates for the SPD K). Usually the warm start is right and this is one solve; all
  // joints stuck costs no factorisation at all. Returns false when it did not settle within
  // max_iter switches (the caller then uses Bullet's Dantzig solver).
  bool SolveActiveSet(int max_iter) {
    double scale_v = 1.0, scale_p = 0.0;
    for (int j = 0; j < n; ++j) {
      if (!(lo[j] < hi[j])) {
        state[j] = kFixed;
      } else if (state[j] == kFixed || (state[j] == kLow && lo[j] == -kInf) ||
                 (state[j] == kHigh && hi[j] == kInf)) {
        state[j] = kStuck;
      }
      scale_v = std::max(scale_v, std::abs(v_free[j]));
      scale_p = std::max(scale_p, std::abs(b[j]));
      if (std::isfinite(lo[j])) scale_p = std::max(scale_p, -lo[j]);
      if (std::isfinite(hi[j])) scale_p = std::max(scale_p, hi[j]);
    }
    const double tol_v = 1e-12 * scale_v, tol_p = 1e-12 * scale_p;
    for (int iter = 0;; ++iter) {
      int nf = 0;
      for (int j = 0; j < n; ++j) {
        if (state[j] == kStuck) continue;
        P[j] = state[j] == kHigh ? hi[j] : lo[j];
        idx[nf++] = j;
      }
      for (int a = 0; a < nf; ++a) {
        for (int c = a; c < nf; ++c) Kf(c, a) = K(idx[c], idx[a]);
        rf[a] = b[idx[a]] + P[idx[a]];
      }
      v_plus.setZero();
      if (nf > 0) {
        Eigen::Ref<Eigen::MatrixXd> block = Kf.topLeftCorner(nf, nf);
        Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>, Eigen::Lower> chol(block);
        if (chol.info() != Eigen::Success) return false;
        auto r = rf.head(nf);
        chol.solveInPlace(r);
        for (int a = 0; a < nf; ++a) v_plus[idx[a]] = r[a];
      }
      int violations = 0, last = -1;
      for (int j = 0; j < n; ++j) {
        bool bad = false;
        if (state[j] == kStuck) {
          P[j] = K.col(j).dot(v_plus) - b[j];
          bad = P[j] < lo[j] - tol_p || P[j] > hi[j] + tol_p;
        } else if (state[j] == kLow) {
          bad = v_plus[j] < -tol_v;
        } else if (state[j] == kHigh) {
          bad = v_plus[j] > tol_v;
        }
        if (bad) {
          flip[violations++] = j;
          last = j;
        }
      }
      if (violations == 0) {
        for (int j = 0; j < n; ++j) {
          if (state[j] == kStuck) P[j] = std::clamp(P[j], lo[j], hi[j]);
        }
        return true;
      }
      if (iter >= max_iter) return false;
      if (iter >= 3) {  // Murty: only the last violator
        flip[0] = last;
        violations = 1;
      }
      for (int k = 0; k < violations; ++k) {
        const int j = flip[k];
        if (state[j] == kStuck) {
          state[j] = P[j] < lo[j] ? kLow : kHigh;
        } else {
          state[j] = kStuck;
        }
      }
    }
  }

  // Bullet's Dantzig box-LCP solver (btSolveDantzigLCP, BulletDynamics/MLCPSolvers) on the
  // Delassus form v+ = w + W P, W = K^-1 (one Cholesky of K), w = W b. Used with
  // FrictionSolver::kDantzig, and as the fallback of the active-set solver.
  void SolveDantzig() {
    llt.compute(K);
    W = llt.solve(eye);
    w = llt.solve(b);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) dz_A[static_cast<size_t>(i * n + j)] = 0.5 * (W(i, j) + W(j, i));
      dz_b[i] = -w[i];
      dz_x[i] = 0.0;
      dz_w[i] = 0.0;
      dz_lo[i] = lo[i];
      dz_hi[i] = hi[i];
    }
    bool ok;
    {
      // btSolveDantzigLCP keeps its error flag in a global: one solve at a time.
      static std::mutex dantzig_mutex;
      std::lock_guard<std::mutex> lock(dantzig_mutex);
      ok = btSolveDantzigLCP(n, &dz_A[0], &dz_x[0], &dz_b[0], &dz_w[0], 0, &dz_lo[0], &dz_hi[0],
                             nullptr, dz_scratch);
    }
    for (int j = 0; j < n; ++j) {
      const double pj = ok && std::isfinite(dz_x[j]) ? dz_x[j] : 0.0;
      P[j] = lo[j] < hi[j] ? std::clamp(pj, lo[j], hi[j]) : lo[j];
    }
    v_plus = w;
    v_plus.noalias() += W * P;
    // The warm start of the next active-set solve.
    for (int j = 0; j < n; ++j) {
      if (!(lo[j] < hi[j])) {
        state[j] = kFixed;
      } else if (P[j] <= lo[j]) {
        state[j] = kLow;
      } else if (P[j] >= hi[j]) {
        state[j] = kHigh;
      } else {
        state[j] = kStuck;
      }
    }
  }

  bool Fail(const char* reason) {
    s.diverged = true;
    s.divergence_reason = reason;
    return false;
  }

  bool Step(const Eigen::VectorXd& tau_cmd) {
    if (s.diverged) return false;
    if (tau_cmd.size() != n) return Fail("torque command has the wrong size");
    if (!tau_cmd.allFinite()) return Fail("non-finite torque command");
    const double h = opt.dt / opt.substeps;
    s.any_saturated = false;
    for (int j = 0; j < n; ++j) {
      double tj = tau_cmd[j];
      s.saturated[j] = 0;
      if (opt.torque_limits && std::abs(tj) > torque_limit[j]) {
        tj = std::clamp(tj, -torque_limit[j], torque_limit[j]);
        s.saturated[j] = 1;
        s.any_saturated = true;
      }
      s.tau[j] = tj;
    }
    s.tau_cmd = tau_cmd;
    q = s.q;
    v = s.qd;
    sum_ext.setZero();
    sum_fric.setZero();
    sum_lim.setZero();
    // The first substep starts at s.q: kinematics a caller already had computed there through
    // Kinematics() are used as they are (one pass per tick for the plant and its user).
    bool shared = md_at_state;
    md_at_state = false;
    for (int k = 0; k < opt.substeps; ++k) {
      const bool kinematics = any_wrench || shared;
      if (kinematics && !shared) ForwardKinematics(model, *md, q);
      shared = false;
      WrenchTorques(ext_sub);
      u_free = s.tau + tau_d_held + ext_sub;
      fric_sub.setZero();
      if (opt.coulomb == CoulombModel::kExplicit) {
        for (int j = 0; j < n; ++j) fric_sub[j] = fc[j] * Sign(v[j]) + fv[j] * v[j];
        u_free -= fric_sub;
      }
      const bool have_a0 = Impulses(h, u_free, fric_imp, lim_sub, kinematics);
      fric_sub += fric_imp;
      u = u_free - fric_imp + lim_sub;
      if (opt.integrator == Integrator::kRK4) {
        Rk4Substep(h, have_a0);
      } else if (opt.integrator == Integrator::kBulletWorldRK4) {
        BulletWorldSubstep(h);
      } else {
        EulerSubstep(h, have_a0);
      }
      ClampToStops();
      if (!q.allFinite() || !v.allFinite()) return Fail("non-finite joint state");
      if (v.cwiseAbs().maxCoeff() > opt.max_speed) return Fail("joint speed above max_speed");
      sum_ext += ext_sub;
      sum_fric += fric_sub;
      sum_lim += lim_sub;
    }
    const double inv = 1.0 / opt.substeps;
    s.q = q;
    s.qd = v;
    s.tau_ext = sum_ext * inv;
    s.friction = sum_fric * inv;
    s.tau_limit = sum_lim * inv;
    s.tau_d = tau_d_held;
    s.rho = s.tau_d + s.tau_ext - s.friction;
    s.any_at_limit = s.at_limit.any();
    s.t += opt.dt;
    ++s.steps;
    return true;
  }

  const ArmData& Kinematics() {
    if (!md_at_state) {
      ForwardKinematics(model, *md, s.q);
      md_at_state = true;
    }
    return *md;
  }

  Eigen::Isometry3d BodyPose(int body) {
    vtmp.setZero();
    SetBulletState(s.q, vtmp);
    mb->forwardKinematics(world_to_local, local_origin);
    return FromBt(mb->getLink(body).m_cachedWorldTransform) * link_in_body[body].inverse();
  }
};

BulletPlant::BulletPlant(const ArmModel& model, const PlantOptions& options)
    : impl_(std::make_unique<Impl>(model, options)) {}

BulletPlant::~BulletPlant() = default;

int BulletPlant::dof() const { return impl_->n; }
const ArmModel& BulletPlant::model() const { return impl_->model; }
const PlantOptions& BulletPlant::options() const { return impl_->opt; }

void BulletPlant::Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) {
  impl_->Reset(q0, qd0);
}

void BulletPlant::Reset(const Eigen::VectorXd& q0) {
  impl_->Reset(q0, Eigen::VectorXd::Zero(impl_->n));
}

bool BulletPlant::Step(const Eigen::VectorXd& tau) { return impl_->Step(tau); }

const PlantState& BulletPlant::state() const { return impl_->s; }
const ArmData& BulletPlant::Kinematics() const { return impl_->Kinematics(); }
bool BulletPlant::diverged() const { return impl_->s.diverged; }

// The state's layout: t, steps, the nine vectors of PlantState, saturated, at_limit, three
// flags, tau_d_held, the solver's impulses P and states, per body a wrench (active, force,
// torque, point), any_wrench.
namespace {
constexpr int kWrenchValues = 10;
}

size_t BulletPlant::StateSize() const {
  const size_t n = static_cast<size_t>(impl_->n);
  return 2 + 9 * n + 2 * n + 3 + 3 * n + kWrenchValues * n + 1;
}

void BulletPlant::SaveState(double* out) const {
  const Impl& m = *impl_;
  const PlantState& s = m.s;
  *out++ = s.t;
  *out++ = static_cast<double>(s.steps);
  for (const Eigen::VectorXd* v :
       {&s.q, &s.qd, &s.tau_cmd, &s.tau, &s.friction, &s.tau_d, &s.tau_ext, &s.rho, &s.tau_limit}) {
    out = std::copy(v->data(), v->data() + m.n, out);
  }
  for (const Eigen::VectorXi* v : {&s.saturated, &s.at_limit}) {
    for (int j = 0; j < m.n; ++j) *out++ = (*v)[j];
  }
  *out++ = s.any_saturated ? 1.0 : 0.0;
  *out++ = s.any_at_limit ? 1.0 : 0.0;
  *out++ = s.diverged ? 1.0 : 0.0;
  out = std::copy(m.tau_d_held.data(), m.tau_d_held.data() + m.n, out);
  out = std::copy(m.P.data(), m.P.data() + m.n, out);
  for (int j = 0; j < m.n; ++j) *out++ = m.state[static_cast<size_t>(j)];
  for (const Wrench& wr : m.wrenches) {
    *out++ = wr.active ? 1.0 : 0.0;
    out = std::copy(wr.force.data(), wr.force.data() + 3, out);
    out = std::copy(wr.torque.data(), wr.torque.data() + 3, out);
    out = std::copy(wr.point.data(), wr.point.data() + 3, out);
  }
  *out = m.any_wrench ? 1.0 : 0.0;
}

bool BulletPlant::RestoreState(const double* in, size_t size) {
  Impl& m = *impl_;
  if (size != StateSize()) return false;
  const int n = m.n;
  // Flags 0/1, solver states in range, every number finite: checked before anything changes.
  for (size_t i = 0; i < size; ++i) {
    if (!std::isfinite(in[i])) return false;
  }
  auto flag = [](double v) { return v == 0.0 || v == 1.0; };
  const double* flags = in + 2 + 9 * n;
  for (int i = 0; i < 2 * n + 3; ++i) {
    if (!flag(flags[i])) return false;
  }
  const double* states = flags + 2 * n + 3 + 2 * n;
  for (int j = 0; j < n; ++j) {
    if (states[j] != std::round(states[j]) || states[j] < kFixed || states[j] > kStuck) {
      return false;
    }
  }
  const double* wr_in = states + n;
  for (int b = 0; b <= n; ++b) {
    if (!flag(wr_in[b * kWrenchValues])) return false;  // (b == n: any_wrench)
  }
  if (!(in[1] >= 0.0)) return false;
  PlantState& s = m.s;
  s.t = *in++;
  s.steps = static_cast<long>(*in++);
  for (Eigen::VectorXd* v :
       {&s.q, &s.qd, &s.tau_cmd, &s.tau, &s.friction, &s.tau_d, &s.tau_ext, &s.rho, &s.tau_limit}) {
    std::copy(in, in + n, v->data());
    in += n;
  }
  for (Eigen::VectorXi* v : {&s.saturated, &s.at_limit}) {
    for (int j = 0; j < n; ++j) (*v)[j] = *in++ != 0.0 ? 1 : 0;
  }
  s.any_saturated = *in++ != 0.0;
  s.any_at_limit = *in++ != 0.0;
  s.diverged = *in++ != 0.0;
  s.divergence_reason = s.diverged ? "diverged before the state was saved" : "";
  std::copy(in, in + n, m.tau_d_held.data());
  in += n;
  std::copy(in, in + n, m.P.data());
  in += n;
  for (int j = 0; j < n; ++j) m.state[static_cast<size_t>(j)] = static_cast<signed char>(*in++);
  for (Wrench& wr : m.wrenches) {
    wr.active = *in++ != 0.0;
    std::copy(in, in + 3, wr.force.data());
    std::copy(in + 3, in + 6, wr.torque.data());
    std::copy(in + 6, in + 9, wr.point.data());
    in += 9;
  }
  m.any_wrench = *in != 0.0;
  m.md_at_state = false;  // the kinematics cache is of the state before
  return true;
}

void BulletPlant::SetFriction(const Eigen::VectorXd& coulomb, const Eigen::VectorXd& viscous) {
  const int n = impl_->n;
  if (coulomb.size() != n || viscous.size() != n) {
    throw std::invalid_argument("plant: friction vectors must have size " + std::to_string(n));
  }
  if ((coulomb.array() < 0.0).any() || (viscous.array() < 0.0).any() || !coulomb.allFinite() ||
      !viscous.allFinite()) {
    throw std::invalid_argument("plant: friction coefficients must be finite and >= 0");
  }
  impl_->fc = coulomb;
  impl_->fv = viscous;
}

void BulletPlant::SetCoulombModel(CoulombModel model) { impl_->opt.coulomb = model; }

void BulletPlant::SetTimeStep(double dt) {
  PlantOptions o = impl_->opt;
  o.dt = dt;
  Impl::CheckOptions(o);
  impl_->opt = o;
}

void BulletPlant::SetSubsteps(int substeps) {
  PlantOptions o = impl_->opt;
  o.substeps = substeps;
  Impl::CheckOptions(o);
  impl_->opt = o;
}

void BulletPlant::SetIntegrator(Integrator integrator) { impl_->opt.integrator = integrator; }
void BulletPlant::SetJointLimitsEnabled(bool enabled) { impl_->opt.joint_limits = enabled; }
void BulletPlant::SetTorqueLimitsEnabled(bool enabled) { impl_->opt.torque_limits = enabled; }

void BulletPlant::SetTorqueLimits(const Eigen::VectorXd& limits) {
  if (limits.size() != impl_->n || (limits.array() < 0.0).any()) {
    throw std::invalid_argument("plant: torque limits must be >= 0, one per joint");
  }
  impl_->torque_limit = limits;
}

void BulletPlant::SetGravity(const Eigen::Vector3d& gravity) {
  if (!gravity.allFinite()) throw std::invalid_argument("plant: gravity must be finite");
  impl_->model.gravity = gravity;
  impl_->gravity = ToBt(gravity);
}

bool BulletPlant::SetJointDisturbance(const Eigen::VectorXd& tau_d) {
  if (tau_d.size() != impl_->n || !tau_d.allFinite()) return false;
  impl_->tau_d_held = tau_d;
  return true;
}

bool BulletPlant::SetExternalWrench(int body, const Eigen::Vector3d& force,
                                    const Eigen::Vector3d& torque, const Eigen::Vector3d& point) {
  if (body < 0 || body >= impl_->n || !force.allFinite() || !torque.allFinite() ||
      !point.allFinite()) {
    return false;
  }
  Wrench& w = impl_->wrenches[body];
  w.active = true;
  w.force = force;
  w.torque = torque;
  w.point = point;
  impl_->any_wrench = true;
  return true;
}

bool BulletPlant::SetFrameWrench(int frame, const Eigen::Vector3d& force,
                                 const Eigen::Vector3d& torque) {
  const ArmModel& m = impl_->model;
  if (frame == -1) frame = m.tip_frame;
  if (frame < 0 || frame >= static_cast<int>(m.frames.size())) return false;
  const Frame& f = m.frames[frame];
  if (f.body < 0) return true;  // fixed to the base: moves nothing
  return SetExternalWrench(f.body, force, torque, f.placement.translation());
}

void BulletPlant::ClearExternalWrenches() {
  for (Wrench& w : impl_->wrenches) w = Wrench{};
  impl_->any_wrench = false;
}

Eigen::Isometry3d BulletPlant::BodyPose(int body) const {
  if (body < 0 || body >= impl_->n) return Eigen::Isometry3d::Identity();
  return impl_->BodyPose(body);
}

Eigen::Isometry3d BulletPlant::FramePose(int frame) const {
  const ArmModel& m = impl_->model;
  if (frame == -1) frame = m.tip_frame;
  if (frame < 0 || frame >= static_cast<int>(m.frames.size())) {
    return Eigen::Isometry3d::Identity();
  }
  const Frame& f = m.frames[frame];
  const Eigen::Isometry3d parent = f.body < 0 ? Eigen::Isometry3d::Identity() : BodyPose(f.body);
  return parent * f.placement;
}

void BulletPlant::ForwardDynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                  const Eigen::VectorXd& tau, Eigen::VectorXd& qdd) const {
  const int n = impl_->n;
  if (q.size() != n || qd.size() != n || tau.size() != n) {
    throw std::invalid_argument("plant: ForwardDynamics expects vectors of size " +
                                std::to_string(n));
  }
  qdd.resize(n);
  impl_->Accel(q, qd, tau, qdd);
}

void BulletPlant::MassMatrix(const Eigen::VectorXd& q, Eigen::MatrixXd& M) const {
  if (q.size() != impl_->n) throw std::invalid_argument("plant: MassMatrix: wrong q size");
  impl_->ComputeInverseInertia(q);
  M = impl_->A.inverse();
}

}  // namespace armlab
