#include "control/ik.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace armlab::control {

IkSolverType ParseIkSolver(const std::string& name) {
  if (name == "dls") return IkSolverType::kDls;
  if (name == "igdik") return IkSolverType::kIgdik;
  if (name == "gradnorm") return IkSolverType::kGradNorm;
  throw std::invalid_argument("unknown IK solver '" + name + "' (expected dls, igdik, gradnorm)");
}

const char* ToString(IkSolverType type) {
  switch (type) {
    case IkSolverType::kDls:
      return "dls";
    case IkSolverType::kIgdik:
      return "igdik";
    case IkSolverType::kGradNorm:
      return "gradnorm";
  }
  return "?";
}

NullSpaceTask ParseNullSpaceTask(const std::string& name) {
  if (name == "none") return NullSpaceTask::kNone;
  if (name == "limits") return NullSpaceTask::kLimits;
  if (name == "rest") return NullSpaceTask::kRest;
  throw std::invalid_argument("unknown null-space task '" + name +
                              "' (expected none, limits, rest)");
}

const char* ToString(NullSpaceTask task) {
  switch (task) {
    case NullSpaceTask::kNone:
      return "none";
    case NullSpaceTask::kLimits:
      return "limits";
    case NullSpaceTask::kRest:
      return "rest";
  }
  return "?";
}

const char* ToString(IkStatus status) {
  switch (status) {
    case IkStatus::kConverged:
      return "converged";
    case IkStatus::kIterationCap:
      return "iteration_cap";
    case IkStatus::kSingular:
      return "singular";
  }
  return "?";
}

DampedLeastSquares::DampedLeastSquares(int n) : A_(n, n), ldlt_(n), g_(n) {
  ldlt_.compute(Eigen::MatrixXd::Identity(n, n));  // defined state, so copies are valid
  llt6_.compute(Matrix6d::Identity());
}

void DampedLeastSquares::Factor(const Matrix6Xd& J, double damping) {
  J_ = &J;
  if (J.cols() >= 6) {
    A6_.noalias() = J * J.transpose();
    A6_.diagonal().array() += damping;
    llt6_.compute(A6_);
  } else {
    A_.noalias() = J.transpose() * J;
    A_.diagonal().array() += damping;
    ldlt_.compute(A_);
  }
}

void DampedLeastSquares::Solve(const Vector6d& y, Eigen::VectorXd* out) {
  const Matrix6Xd& J = *J_;
  if (J.cols() >= 6) {
    out->noalias() = J.transpose() * llt6_.solve(y);
  } else {
    g_.noalias() = J.transpose() * y;
    *out = ldlt_.solve(g_);
  }
}

IkSolver::IkSolver(const ArmModel& model)
    : model_(model),
      data_(model),
      n_(model.dof()),
      lower_(model.LowerLimits()),
      upper_(model.UpperLimits()),
      q_(n_),
      q_try_(n_),
      dq_(n_),
      g_(n_),
      v_(n_),
      r_(n_),
      best_q_(n_),
      z_(n_),
      mid_(n_),
      half_(n_),
      fk_q_(n_),
      J_(6, n_),
      Jf_(6, n_),
      A_(n_, n_),
      ldlt_(n_),
      dls_(n_) {
  has_limits_ = (lower_.array().isFinite() || upper_.array().isFinite()).any();
  double sum_half = 0.0;
  int finite = 0;
  for (int i = 0; i < n_; ++i) {
    const bool both = std::isfinite(lower_[i]) && std::isfinite(upper_[i]);
    mid_[i] = both ? 0.5 * (lower_[i] + upper_[i]) : 0.0;
    half_[i] = both ? std::max(0.5 * (upper_[i] - lower_[i]), 1e-6) : 0.0;  // 0: no limit
    if (both) {
      sum_half += half_[i];
      ++finite;
    }
  }
  hbar_ = finite ? sum_half / finite : 1.0;
  ldlt_.compute(Eigen::MatrixXd::Identity(n_, n_));  // defined state, so copies are valid
  result_.q.setZero(n_);
}

void IkSolver::NullSpaceGradient(const Eigen::VectorXd& q, const IkOptions& o,
                                 Eigen::VectorXd* z) const {
  z->setZero(n_);
  const double k = o.null_space_weight;
  if (k == 0.0 || o.null_space == NullSpaceTask::kNone) return;
  for (int i = 0; i < n_; ++i) {
    if (o.null_space == NullSpaceTask::kLimits) {
      if (half_[i] > 0) (*z)[i] = -k * hbar_ * hbar_ * (q[i] - mid_[i]) / (half_[i] * half_[i]);
    } else {
      const double rest = o.rest_q.size() == n_ ? o.rest_q[i] : mid_[i];
      (*z)[i] = -k * (q[i] - rest);
    }
  }
}

void IkSolver::Project(Eigen::VectorXd& q, const IkOptions& o) const {
  if (o.respect_limits && has_limits_) q = q.cwiseMax(lower_).cwiseMin(upper_);
}

void IkSolver::Kinematics(const Eigen::VectorXd& q) {
  FrameForwardKinematics(model_, data_, q);  // bodies and the tip: all the solver reads
  fk_q_ = q;
  fk_valid_ = true;
}

const ArmData* IkSolver::KinematicsAt(const Eigen::VectorXd& q) const {
  // Bitwise: the same q gives the same pass (-0.0 and 0.0 need not).
  const bool same =
      fk_valid_ && q.size() == fk_q_.size() &&
      std::memcmp(q.data(), fk_q_.data(), sizeof(double) * static_cast<size_t>(q.size())) == 0;
  return same ? &data_ : nullptr;
}

void IkSolver::Jacobian() {
  if (!KinematicsAt(q_)) Kinematics(q_);
  FrameJacobianFromKinematics(model_, data_, -1, &J_);
}

double IkSolver::Evaluate(const Eigen::Isometry3d& target, const Eigen::VectorXd& q, double w) {
  Kinematics(q);
  dx_ = PoseError(target, data_.oMtip);
  pos_err_ = dx_.head<3>().norm();
  rot_err_ = dx_.tail<3>().norm();
  dx_.tail<3>() *= w;
  return 0.5 * dx_.squaredNorm();
}

bool IkSolver::Done(const IkOptions& o) const {
  return pos_err_ <= o.tol_position && rot_err_ <= o.tol_rotation;
}

// Levenberg-Marquardt: a step is kept only if it lowers the cost; the damping falls on success
// (towards Gauss-Newton, quadratic convergence) and rises on failure (towards a short gradient
// step).
void IkSolver::Dls(const Eigen::Isometry3d& target, const IkOptions& o, int budget) {
  const double w = o.rotation_weight;
  double cost = Evaluate(target, q_, w);
  Vector6d dx = dx_;
  double pos = pos_err_, rot = rot_err_;
  double lambda = o.dls_lambda0;
  status_ = IkStatus::kIterationCap;
  for (int it = 0; it < budget; ++it) {
    if (pos <= o.tol_position && rot <= o.tol_rotation) {
      status_ = IkStatus::kConverged;
      break;
    }
    ++iters_;
    Jacobian();  // at q_: on the pass of the last Evaluate
    J_.bottomRows<3>() *= w;
    bool accepted = false;
    while (!accepted) {
      // Bounded step: joints at a limit whose step points outwards are frozen and the step
      // re-solved without them (active set), the rest is projected afterwards.
      Jf_ = J_;
      for (int pass = 0; pass <= n_; ++pass) {
        // dq = (Jf^T Jf + lambda I)^-1 Jf^T dx (frozen joints have zero columns).
        dls_.Factor(Jf_, lambda);
        dls_.Solve(dx, &dq_);
        bool changed = false;
        if (o.respect_limits && has_limits_) {
          for (int i = 0; i < n_; ++i) {
            if (Jf_.col(i).isZero(0.0)) continue;
            if ((q_[i] <= lower_[i] && dq_[i] < 0) || (q_[i] >= upper_[i] && dq_[i] > 0)) {
              Jf_.col(i).setZero();
              changed = true;
            }
          }
        }
        if (!changed) break;
      }
      const double step = dq_.norm();
      if (step > o.dls_max_step) dq_ *= o.dls_max_step / step;
      q_try_ = q_ + dq_;
      Project(q_try_, o);
      const double c = Evaluate(target, q_try_, w);
      if (c < cost) {
        q_ = q_try_;
        cost = c;
        dx = dx_;
        pos = pos_err_;
        rot = rot_err_;
        lambda = std::max(lambda / o.dls_down, o.dls_lambda_min);
        accepted = true;
      } else {
        lambda *= o.dls_up;
        if (lambda > o.dls_lambda_max) break;
      }
    }
    if (!accepted) {
      status_ = IkStatus::kSingular;
      break;
    }
  }
  pos_err_ = pos;
  rot_err_ = rot;
  if (pos <= o.tol_position && rot <= o.tol_rotation) status_ = IkStatus::kConverged;
}

// IGDIK (Eqs. 11-13) and gradient normalization. The best iterate is kept (momentum
// overshoots).
void IkSolver::Gradient(const Eigen::Isometry3d& target, const IkOptions& o, int budget) {
  const double w = o.rotation_weight;
  double cost = Evaluate(target, q_, w);
  double best = cost, best_pos = pos_err_, best_rot = rot_err_;
  best_q_ = q_;
  v_.setZero();
  r_.setZero();
  status_ = IkStatus::kIterationCap;
  for (int it = 0; it < budget; ++it) {
    if (Done(o)) {
      status_ = IkStatus::kConverged;
      break;
    }
    ++iters_;
    Jacobian();  // at q_: on the pass of the last Evaluate
    J_.bottomRows<3>() *= w;
    g_.noalias() = J_.transpose() * dx_;  // descent direction of 1/2 |dX|^2 (Eq. 10)
    const double gn = g_.norm();
    if (!(gn > 1e-300)) {
      status_ = IkStatus::kSingular;
      break;
    }
    if (o.solver == IkSolverType::kIgdik) {
      if (o.igdik_ema) {
        r_ = o.igdik_beta * r_ + (1.0 - o.igdik_beta) * g_.cwiseAbs2();
      } else {
        r_ += g_.cwiseAbs2();  // Eq. 12
      }
      v_ = o.igdik_p * v_ +
           o.igdik_a * g_.cwiseQuotient((r_.array() + o.igdik_sigma).sqrt().matrix());
      q_ += v_;  // Eq. 13
    } else {
      q_ += (o.gradnorm_a / gn) * g_;
    }
    Project(q_, o);
    cost = Evaluate(target, q_, w);
    if (cost < best) {
      best = cost;
      best_q_ = q_;
      best_pos = pos_err_;
      best_rot = rot_err_;
    }
  }
  q_ = best_q_;
  pos_err_ = best_pos;
  rot_err_ = best_rot;
  if (Done(o)) status_ = IkStatus::kConverged;
}

void IkSolver::NullStep(const IkOptions& o) {
  NullSpaceGradient(q_, o, &z_);
  Jacobian();
  J_.bottomRows<3>() *= o.rotation_weight;
  A_.noalias() = J_.transpose() * J_;
  A_.diagonal().array() += 1e-9;
  ldlt_.compute(A_);
  g_.noalias() = J_.transpose() * (J_ * z_);
  dq_ = z_ - ldlt_.solve(g_);  // (I - J^+ J) z
  q_ += dq_;
  Project(q_, o);
}

void IkSolver::Attempt(const Eigen::Isometry3d& target, const IkOptions& o, int budget) {
  Project(q_, o);
  if (o.solver == IkSolverType::kDls) {
    Dls(target, o, budget);
  } else {
    Gradient(target, o, budget);
  }
  // Secondary task once the pose is reached: null-space steps, each followed by re-converging
  // the pose (the step leaves it to second order), while the posture still moves.
  if (o.null_space == NullSpaceTask::kNone || o.null_space_weight == 0.0 ||
      status_ != IkStatus::kConverged) {
    return;
  }
  best_q_ = q_;
  for (int k = 0; k < o.null_space_iterations; ++k) {
    NullStep(o);
    const double null_step = dq_.norm();  // before the re-convergence reuses dq_
    if (o.solver == IkSolverType::kDls) {
      Dls(target, o, budget);
    } else {
      Gradient(target, o, budget);
    }
    if (status_ != IkStatus::kConverged) break;
    best_q_ = q_;
    if (null_step < 1e-9) break;
  }
  q_ = best_q_;
  Evaluate(target, q_, o.rotation_weight);
  status_ = Done(o) ? IkStatus::kConverged : status_;
}

const IkResult& IkSolver::Solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                                const IkOptions& options) {
  iters_ = 0;
  q_ = seed;
  Attempt(target, options, options.max_iterations);
  result_.q = q_;
  result_.status = status_;
  result_.position_error = pos_err_;
  result_.rotation_error = rot_err_;
  result_.attempts = 1;
  auto score = [&](double p, double r) { return p + options.rotation_weight * r; };
  double best = score(pos_err_, rot_err_);
  if (status_ != IkStatus::kConverged && options.restarts > 0) {
    rng_.seed(options.seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    for (int k = 0; k < options.restarts; ++k) {
      for (int i = 0; i < n_; ++i) {
        const double lo = std::isfinite(lower_[i]) ? lower_[i] : -M_PI;
        const double hi = std::isfinite(upper_[i]) ? upper_[i] : M_PI;
        q_[i] = lo + (hi - lo) * u(rng_);
      }
      Attempt(target, options, options.max_iterations);
      ++result_.attempts;
      const double s = score(pos_err_, rot_err_);
      if (status_ == IkStatus::kConverged || s < best) {
        best = s;
        result_.q = q_;
        result_.status = status_;
        result_.position_error = pos_err_;
        result_.rotation_error = rot_err_;
      }
      if (status_ == IkStatus::kConverged) break;
    }
  }
  result_.iterations = iters_;
  return result_;
}

}  // namespace armlab::control
