// The simulated arm: a Bullet btMultiBody (Featherstone, double precision) built from an
// ArmModel, plus the plant-side effects a controller only sees through the state: joint
// friction, external joint torques, external wrenches, joint and torque limits.
//
// Plant equation (paper-notes.md sign convention):
//   M(q) qdd + C(q, qd) qd + G(q) = tau + rho + tau_limit,
//   rho = tau_d + J^T F_ext - F(qd),   F(qd) = Fc sign(qd) + Fv qd   (per joint)
// tau is the motor torque after saturation, tau_limit the reaction of the joint stops.
//
// One Step(tau) advances exactly dt (in `substeps` equal substeps) with tau held constant.
// tau_d and the external wrenches are held over each substep (the wrench is mapped to joint
// torques J(q)^T F at the start of every substep). Friction and the joint stops act at the end of
// every substep as implicit, velocity-level impulses: viscous friction is backward Euler (stable
// for any Fv dt / M), Coulomb friction is set-valued at qd = 0 (sign(0) is in [-1, 1], chosen so
// that a joint sticks while the rest of the load stays below Fc: stick-slip, solved as a small
// box LCP over Bullet's M^-1). CoulombModel::kExplicit gives the textbook sign(qd) with
// sign(0) = 0 instead, evaluated at the start of each substep (chatters on light joints).
//
// The reported friction, tau_ext and rho of a step are the means over its substeps of what was
// applied, so rho is exactly the lumped disturbance the dynamics saw.
//
// Step() allocates nothing and throws nothing (except with kBulletWorldRK4, whose Bullet code
// allocates); a non-finite or runaway state sets diverged() with a reason, leaves the state at
// the last good step and refuses to step until Reset(). Not thread-safe: even the const queries
// (BodyPose, ForwardDynamics) use the btMultiBody as scratch; call them from the thread that
// steps, and publish snapshots to others.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>

#include "engine/model/model.h"
#include "engine/model/robot_interface.h"

namespace armlab {

struct ArmData;

enum class Integrator {
  kSemiImplicitEuler,  // Bullet's own multibody step: velocities, then positions (1st order)
  kRK4,                // classic RK4 over Bullet's articulated-body forward dynamics
  kBulletWorldRK4,     // Bullet's own RK4 flag in btMultiBodyDynamicsWorld (allocates per step)
};

enum class CoulombModel {
  kStickSlip,  // implicit, sign(0) in [-1, 1]: joints stick (default)
  kExplicit,   // Fc sign(qd) with sign(0) = 0 at the start of each substep
};

// How the stick-slip friction / joint-stop impulses (a box LCP) are solved; both give the
// unique solution of the same problem (engine/plant/README.md).
enum class FrictionSolver {
  kActiveSet,  // warm-started active set on K = M + h Fv (default; Dantzig as its fallback)
  kDantzig,    // Bullet's btSolveDantzigLCP on the Delassus matrix (M + h Fv)^-1, every substep
};

const char* IntegratorName(Integrator integrator);  // "rk4", "euler", "bullet-rk4"
// Parses "rk4", "euler" or "bullet-rk4"; returns false on anything else.
bool ParseIntegrator(const std::string& name, Integrator* integrator);

struct PlantOptions {
  double dt = 1e-3;  // s, one Step()
  // Substeps per Step(). Default RK4 x 1 at 1 ms, measured (engine/plant/README.md): 1.2e-7 rad
  // after a violent 1 s swing against RK4 at 0.1 ms; 2.7e-5 m RMS at the tip on a tracked motion
  // with the paper's friction (against 20 substeps).
  int substeps = 1;
  Integrator integrator = Integrator::kRK4;
  CoulombModel coulomb = CoulombModel::kStickSlip;
  FrictionSolver friction_solver = FrictionSolver::kActiveSet;
  bool joint_limits = false;   // inelastic stops at the model's position limits
  bool torque_limits = false;  // clamp |tau| to the model's effort limits
  double max_speed = 1e3;      // |qd| above this (rad/s, m/s) counts as divergence
};

struct PlantState {
  double t = 0.0;
  long steps = 0;
  Eigen::VectorXd q, qd;
  Eigen::VectorXd tau_cmd;    // command given to the last Step()
  Eigen::VectorXd tau;        // applied motor torque after saturation
  Eigen::VectorXd friction;   // F(qd): friction torque (acts as -F), mean over the last step
  Eigen::VectorXd tau_d;      // external joint torque of the last step
  Eigen::VectorXd tau_ext;    // J^T F_ext of the external wrenches, mean over the last step
  Eigen::VectorXd rho;        // lumped disturbance tau_d + tau_ext - friction
  Eigen::VectorXd tau_limit;  // joint-stop reaction torque, mean over the last step
  Eigen::VectorXi saturated;  // 1 where |tau_cmd| exceeded the torque limit
  Eigen::VectorXi at_limit;   // 1 where the joint ended the step on a stop
  bool any_saturated = false;
  bool any_at_limit = false;
  bool diverged = false;
  const char* divergence_reason = "";  // static string, empty unless diverged
};

// The plant is also a RobotInterface (engine/model/robot_interface.h) with effort commands:
// built kInactive (Configure() only checks it is not diverged), Write(tau) = Step(tau) while
// active, Read() = (t, q, qd), kFault once diverged (Reset() clears it).
class BulletPlant final : public RobotInterface {
 public:
  // Throws ModelError when the model cannot be simulated (no joints), std::invalid_argument
  // on bad options. The model is copied; its gravity is the plant's gravity.
  explicit BulletPlant(const ArmModel& model, const PlantOptions& options = {});
  ~BulletPlant() override;
  BulletPlant(const BulletPlant&) = delete;
  BulletPlant& operator=(const BulletPlant&) = delete;

  int dof() const override;
  const ArmModel& model() const;
  const PlantOptions& options() const;

  // t = 0, state (q0, qd0), clears the divergence flag and the per-step reports; friction,
  // tau_d, wrenches and options stay. Throws std::invalid_argument on a size mismatch.
  void Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0);
  void Reset(const Eigen::VectorXd& q0);  // qd0 = 0

  // One step of dt with motor torque tau. Returns false (and changes nothing) when the plant
  // has diverged or diverges during this step, or tau has the wrong size or is not finite.
  bool Step(const Eigen::VectorXd& tau);

  const PlantState& state() const;
  bool diverged() const;
  // State snapshots: everything a Step() reads that is not a setting (friction coefficients,
  // options, gravity and limits are the plant's configuration, not its state): the state and
  // the last step's reports, the held joint disturbance, the external wrenches and the
  // stick-slip solver's warm start (its per-joint active set and impulses), as StateSize()
  // doubles, so that RestoreState(SaveState()) then Step() is bit-identical to the Step() the
  // saved plant would have taken. RestoreState returns false (and changes nothing) for another
  // size, a non-finite value or a flag out of range. Both allocation-free.
  size_t StateSize() const;
  void SaveState(double* out) const;
  bool RestoreState(const double* in, size_t size);
  // The model's kinematics (ForwardKinematics: oMb, oMtip, S) at the current state q, computed
  // on first use after a Step() or Reset() and shared with the next Step(), which needs the same
  // pass for its wrenches and friction: a caller reading the true tip pose costs nothing extra.
  // Valid until the next Step(), Reset() or Kinematics() of another state (there is none).
  const ArmData& Kinematics() const;

  // Configuration (between steps; throw std::invalid_argument on bad values).
  void SetFriction(const Eigen::VectorXd& coulomb, const Eigen::VectorXd& viscous);
  void SetCoulombModel(CoulombModel model);
  void SetTimeStep(double dt);
  void SetSubsteps(int substeps);
  void SetIntegrator(Integrator integrator);
  void SetJointLimitsEnabled(bool enabled);
  void SetTorqueLimitsEnabled(bool enabled);
  // Per-joint |tau| bound used when torque limits are enabled (default: model effort limits;
  // +inf for none).
  void SetTorqueLimits(const Eigen::VectorXd& limits);
  void SetGravity(const Eigen::Vector3d& gravity);

  // Disturbances (real-time safe: no allocation, no throw; wrong sizes / indices are ignored
  // and return false).
  bool SetJointDisturbance(const Eigen::VectorXd& tau_d);  // held until changed
  // Wrench on body `body` (model.bodies index): force and torque in base-frame components,
  // force acting at `point` given in the body frame. One wrench per body: setting replaces it.
  bool SetExternalWrench(int body, const Eigen::Vector3d& force, const Eigen::Vector3d& torque,
                         const Eigen::Vector3d& point);
  // Wrench at the origin of model.frames[frame] (-1: the tip frame).
  bool SetFrameWrench(int frame, const Eigen::Vector3d& force,
                      const Eigen::Vector3d& torque = Eigen::Vector3d::Zero());
  void ClearExternalWrenches();

  // Bullet's view of the arm at the current state (for drawing and cross-checks).
  Eigen::Isometry3d BodyPose(int body) const;    // body frame (the model's) in the base frame
  Eigen::Isometry3d FramePose(int frame) const;  // model.frames index, -1: tip
  // Bullet's forward dynamics and inertia at an arbitrary state, without friction or
  // disturbances. They leave the plant's state as it was.
  void ForwardDynamics(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                       const Eigen::VectorXd& tau, Eigen::VectorXd& qdd) const;
  void MassMatrix(const Eigen::VectorXd& q, Eigen::MatrixXd& M) const;

  // RobotInterface (bullet_plant_robot.cpp).
  CommandKind command_kind() const override { return CommandKind::kEffort; }
  bool Configure(std::string* why) override;
  bool Activate(std::string* why) override;
  void Deactivate() override { active_ = false; }
  bool Read(JointState* out) override;
  bool Write(const Eigen::VectorXd& tau) override;
  RobotLifecycle lifecycle() const override;
  std::string StatusText() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  bool active_ = false;
};

}  // namespace armlab
