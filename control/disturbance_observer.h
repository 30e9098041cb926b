// Nonlinear disturbance observer (Eqs. 45-50) on a nominal model:
//   M q_dd + C q_dot + G = tau + rho,   rho_hat_dot = L (rho - rho_hat),   L = c M^-1   (Eq. 46)
// realised without acceleration through z = rho_hat - p, p = c q_dot (Eqs. 47-50).
//
// Discretization (the paper's is continuous): with this arm's wrist (smallest eigenvalue of M
// ~1e-4 kg m^2) c dt lambda_max(M^-1) is ~600 at c = 60, 1 kHz, so forward Euler on Eq. 50
// diverges within milliseconds. Method kExact integrates Eq. 46 exactly over each period with
// M and rho held at their values on the period:
//   rho_bar  = M (q_dot_k - q_dot_{k-1}) / dt + C q_dot_k + G - tau_{k-1}
//              (the period's mean of M q_dd + C q_dot + G - tau: the increment of p = c q_dot
//               over the period is what Eq. 50 uses instead of q_dd)
//   rho_hat_k = rho_bar + E (rho_hat_{k-1} - rho_bar),  E = exp(-c M^-1 dt)
//              = V diag(exp(-c dt / d_i)) V^T with M = V diag(d) V^T (Jacobi)
// The Jacobi iteration is warm-started from the previous tick's eigenvectors (M moves little in
// one period: two or three sweeps instead of a cold start's six or more), with a cold start
// every kColdEvery ticks so that V stays orthogonal to round-off; tests/control checks it
// against the cold start to 1e-12.
// Every mode is stable for any c > 0 and dt (|E| < 1), and c only sets each mode's time
// constant d_i / c. kEuler is Eq. 50 by forward Euler, kept to show the divergence.
#pragma once

#include <Eigen/Dense>

namespace armlab::control {

class DisturbanceObserver {
 public:
  enum class Method { kExact = 0, kEuler = 1 };
  void Resize(int n);
  void Reset(const Eigen::VectorXd& qd0);
  // M, h = C q_dot + G of the nominal model at the current measurement; tau_prev is the
  // torque applied over the period that just ended. Allocation-free.
  const Eigen::VectorXd& Update(const Eigen::MatrixXd& M, const Eigen::VectorXd& h,
                                const Eigen::VectorXd& qd, const Eigen::VectorXd& tau_prev,
                                double c, double dt, Method method);
  const Eigen::VectorXd& rho_hat() const { return rho_hat_; }
  // false: a cold Jacobi start every tick (the reference the warm start is tested against).
  void set_warm_start(bool warm) { warm_ = warm; }
  static constexpr int kColdEvery = 1000;
  static constexpr double kRelTol = 1e-13;  // Jacobi's relative off-diagonal tolerance
  // The observer's state (z, rho_hat, the previous q_dot, the warm start's eigenvectors, its
  // counters) as StateSize() doubles; allocation-free (Controller::SaveState).
  size_t StateSize() const;
  void SaveState(double* out) const;
  void RestoreState(const double* in);

 private:
  void SymmetricEigen(const Eigen::MatrixXd& M);
  bool warm_ = true;
  bool have_v_ = false;
  int since_cold_ = 0;
  Eigen::MatrixXd T_;
  Eigen::VectorXd rho_hat_, qd_prev_, rho_bar_, tmp_, z_;
  Eigen::MatrixXd A_, V_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
  bool first_ = true;
};

}  // namespace armlab::control
