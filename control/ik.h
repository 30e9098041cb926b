// Inverse kinematics of the tip frame: one interface, three solvers.
//
//   dls      damped least squares (Levenberg-Marquardt with adaptive damping): the workhorse
//   igdik    the paper's improved gradient descent, Eqs. 11-13 (momentum + adaptive step)
//   gradnorm Table 1's baseline, theta += a g / ||g||
//
// The pose error is PoseError(target, current) = [p_t - p; log(R_t R^T)] in the base frame
// (log map, engine/model/dynamics.h); the gradient of 1/2 |dX|^2 is -J^T dX with the geometric
// Jacobian. Joint limits are enforced by projection after every step when they are given.
#pragma once

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <random>
#include <string>

#include "engine/model/dynamics.h"
#include "engine/model/model.h"

namespace armlab::control {

enum class IkSolverType { kDls, kIgdik, kGradNorm };

// Secondary task of a redundant arm (n > 6), in the null space of the tip Jacobian:
//   kLimits  away from the joint limits: z_j = -k hbar^2 (q_j - mid_j) / half_j^2 (mid, half:
//            the centre and half width of joint j's range, hbar the mean half width), the
//            descent direction of the normalised distance |(q - mid) / half|^2, so that its
//            projection (I - J^+ J) z never increases that distance to first order
//   kRest    towards a rest posture: z = -k (q - q_rest)
// Solve: once the pose has converged, up to null_space_iterations steps q += (I - J^+ J) z,
// each followed by re-converging the pose. IkReference (paths) moves q along (I - J^+ J) z at
// the rate k (1/s) between samples. On a 6-joint arm the null space is empty.
enum class NullSpaceTask { kNone, kLimits, kRest };
// "none", "limits", "rest"; throws std::invalid_argument on anything else.
NullSpaceTask ParseNullSpaceTask(const std::string& name);
const char* ToString(NullSpaceTask task);
// "dls", "igdik", "gradnorm"; throws std::invalid_argument on anything else.
IkSolverType ParseIkSolver(const std::string& name);
const char* ToString(IkSolverType type);

// kSingular: the solver stalled with the residual above tolerance because the Jacobian lost
// rank in the direction of the error (DLS damping ran away, or the gradient vanished).
enum class IkStatus { kConverged, kIterationCap, kSingular };
const char* ToString(IkStatus status);

struct IkOptions {
  IkSolverType solver = IkSolverType::kDls;
  int max_iterations = 100;      // per attempt (DLS); gradient solvers usually need thousands
  double tol_position = 1e-10;   // m, |p_t - p|
  double tol_rotation = 1e-9;    // rad, |log(R_t R^T)|
  bool respect_limits = true;    // project onto the model's position limits when it has them
  int restarts = 0;              // extra attempts from random seeds after a failed one
  unsigned seed = 1;             // RNG seed of the restarts (deterministic)
  double rotation_weight = 1.0;  // weight of the rotation rows in the cost (m per rad)
  NullSpaceTask null_space = NullSpaceTask::kNone;
  double null_space_weight = 0.0;  // k above (0: off)
  Eigen::VectorXd rest_q;          // kRest posture (empty: the middle of the limits, else 0)
  int null_space_iterations = 50;  // Solve: null-space steps after convergence

  // DLS: solve (J^T J + lambda I) dq = J^T dX; lambda /= dls_down on an accepted step,
  // *= dls_up on a rejected one; stall (kSingular) above dls_lambda_max.
  double dls_lambda0 = 1e-3;
  double dls_down = 10.0, dls_up = 10.0;
  double dls_lambda_min = 1e-12, dls_lambda_max = 1e8;
  double dls_max_step = 0.5;  // rad, step norm cap (keeps cold starts from jumping branches)

  // IGDIK, Eq. 13: v = p v + a / sqrt(r + sigma) g, theta += v, g = J^T dX.
  double igdik_a = 0.02;
  double igdik_p = 0.9;       // momentum ("attenuation factor")
  double igdik_sigma = 1e-4;  // the small constant of Eq. 13
  bool igdik_ema = false;     // false: r as Eq. 12 (running sum); true: exponential average
  double igdik_beta = 0.999;  // EMA factor: r = beta r + (1 - beta) g^2

  // Gradient normalization: theta += a g / ||g|| with a fixed step a (so it stalls near a).
  double gradnorm_a = 1e-5;
};

struct IkResult {
  Eigen::VectorXd q;
  IkStatus status = IkStatus::kIterationCap;
  int iterations = 0;           // summed over attempts
  int attempts = 0;             // 1 + restarts used
  double position_error = 0.0;  // m
  double rotation_error = 0.0;  // rad
  bool converged() const { return status == IkStatus::kConverged; }
};

// The damped least-squares map out = (J^T J + d I)^-1 J^T y = J^T (J J^T + d I)^-1 y of one
// factorisation per J: in task space (6 x 6, fixed size) for n >= 6 joints, where a redundant
// arm's J^T J is singular; in joint space (n x n) for shorter chains, where it is the better
// conditioned. Solve() uses the J given to Factor(), which must outlive it. Allocation-free.
class DampedLeastSquares {
 public:
  explicit DampedLeastSquares(int n);
  void Factor(const Matrix6Xd& J, double damping);
  void Solve(const Vector6d& y, Eigen::VectorXd* out);

 private:
  const Matrix6Xd* J_ = nullptr;
  Matrix6d A6_;
  Eigen::LLT<Matrix6d> llt6_;
  Eigen::MatrixXd A_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  Eigen::VectorXd g_;
};

// Holds its workspace: after construction Solve() allocates nothing (the result's q is sized
// once on the first call).
class IkSolver {
 public:
  explicit IkSolver(const ArmModel& model);
  // Solves from `seed`; on failure retries from `options.restarts` random seeds within the
  // limits (or [-pi, pi] where there are none) and returns the best attempt.
  const IkResult& Solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                        const IkOptions& options);
  const IkResult& result() const { return result_; }
  // The secondary task's joint velocity z(q) (before projection), for `options`.
  void NullSpaceGradient(const Eigen::VectorXd& q, const IkOptions& options,
                         Eigen::VectorXd* z) const;
  const ArmModel& model() const { return model_; }
  // The solver's kinematics if its last pass was at exactly q, else nullptr: body poses, S and
  // the tip frame (FrameForwardKinematics; the other frames are not kept). After Solve usually
  // at result().q, so that a caller gets the tip's J and Jdot qd there without a pass.
  const ArmData* KinematicsAt(const Eigen::VectorXd& q) const;

 private:
  void Kinematics(const Eigen::VectorXd& q);  // FK (bodies, tip) into data_, remembering q
  void Jacobian();                            // J_ at q_, on data_ when it holds q_'s pass
  void Attempt(const Eigen::Isometry3d& target, const IkOptions& o, int budget);
  void Dls(const Eigen::Isometry3d& target, const IkOptions& o, int budget);
  void Gradient(const Eigen::Isometry3d& target, const IkOptions& o, int budget);
  double Evaluate(const Eigen::Isometry3d& target, const Eigen::VectorXd& q, double w);
  void Project(Eigen::VectorXd& q, const IkOptions& o) const;
  void NullStep(const IkOptions& o);
  bool Done(const IkOptions& o) const;

  const ArmModel& model_;
  ArmData data_;
  int n_;
  Eigen::VectorXd lower_, upper_;
  bool has_limits_ = false;
  double hbar_ = 1.0;
  Eigen::VectorXd q_, q_try_, dq_, g_, v_, r_, best_q_, z_, mid_, half_;
  Eigen::VectorXd fk_q_;  // q of data_'s kinematics (valid when fk_valid_)
  bool fk_valid_ = false;
  Vector6d dx_;
  Matrix6Xd J_, Jf_;
  Eigen::MatrixXd A_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;  // NullStep's (I - J^+ J) z
  DampedLeastSquares dls_;             // the DLS step
  double pos_err_ = 0, rot_err_ = 0;
  int iters_ = 0;
  IkStatus status_ = IkStatus::kIterationCap;
  std::mt19937 rng_;
  IkResult result_;
};

}  // namespace armlab::control
