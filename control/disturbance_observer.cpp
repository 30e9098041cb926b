#include "control/disturbance_observer.h"

#include <algorithm>
#include <cmath>

namespace armlab::control {

void DisturbanceObserver::Resize(int n) {
  rho_hat_.setZero(n);
  qd_prev_.setZero(n);
  rho_bar_.setZero(n);
  tmp_.setZero(n);
  z_.setZero(n);
  A_.setZero(n, n);
  V_.setZero(n, n);
  T_.setZero(n, n);
  have_v_ = false;
  ldlt_.compute(Eigen::MatrixXd::Identity(n, n));  // sizes the workspace (and sets its info)
  first_ = true;
}

// Cyclic Jacobi: M = V diag(A) V^T in place (allocation-free, unlike Eigen's
// SelfAdjointEigenSolver, and accurate for the small eigenvalues of the wrist). Warm: starts
// from A = V^T M V with the previous V.
void DisturbanceObserver::SymmetricEigen(const Eigen::MatrixXd& M) {
  const int n = static_cast<int>(M.rows());
  if (warm_ && have_v_ && ++since_cold_ < kColdEvery) {
    T_.noalias() = M * V_;
    A_.noalias() = V_.transpose() * T_;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) A_(p, q) = A_(q, p) = 0.5 * (A_(p, q) + A_(q, p));
  } else {
    A_ = M;
    V_.setIdentity();
    since_cold_ = 0;
  }
  have_v_ = true;
  // Rotations on the raw column-major arrays (A symmetric, both triangles kept): for this size
  // Eigen's generic JacobiRotation application costs several times the arithmetic.
  double* a = A_.data();
  double* v = V_.data();
  // Relative convergence (M is SPD): |a_pq| <= kRelTol sqrt(a_pp a_qq). A residual of that size
  // changes E = f(A), f(d) = exp(-c dt / d), by |a_pq| |f[d_p, d_q]| <= kRelTol / e for close
  // d_p, d_q and less for distant ones, whatever c, dt and the scale of M: the light wrist modes
  // are resolved as finely as the shoulder's.
  // Squared, so that the test costs no square root (it runs for every pair of every sweep).
  constexpr double kTol2 = kRelTol * kRelTol;
  auto small = [&](int p, int q) {
    const double apq = a[p + q * n];
    return apq * apq <= kTol2 * std::abs(a[p + p * n] * a[q + q * n]);
  };
  for (int sweep = 0; sweep < 50; ++sweep) {
    bool converged = true;
    for (int q = 1; q < n && converged; ++q)
      for (int p = 0; p < q && converged; ++p) converged = small(p, q);
    if (converged) break;
    for (int p = 0; p < n; ++p) {
      for (int q = p + 1; q < n; ++q) {
        if (small(p, q)) continue;
        const double apq = a[p + q * n];
        const double app = a[p + p * n], aqq = a[q + q * n];
        const double theta = (aqq - app) / (2.0 * apq);
        // t = tan of the rotation angle, the smaller root of t^2 + 2 theta t - 1 = 0. The warm
        // start leaves a_pq tiny against a_qq - a_pp: for |theta| > 1e8 (most rotations after
        // the first sweep) t = 1 / (2 theta) and c = 1 - t^2 / 2 to within 1e-32 relative,
        // without the two square roots (and theta^2 cannot overflow).
        double t, c;
        if (std::abs(theta) > 1e8) {
          t = 0.5 / theta;
          c = 1.0 - 0.5 * t * t;
        } else {
          t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1.0));
          c = 1.0 / std::sqrt(t * t + 1.0);
        }
        const double sn = t * c;
        for (int k = 0; k < n; ++k) {
          if (k == p || k == q) continue;
          const double akp = a[k + p * n], akq = a[k + q * n];
          a[k + p * n] = a[p + k * n] = c * akp - sn * akq;
          a[k + q * n] = a[q + k * n] = sn * akp + c * akq;
        }
        a[p + p * n] = app - t * apq;
        a[q + q * n] = aqq + t * apq;
        a[p + q * n] = a[q + p * n] = 0.0;
        for (int k = 0; k < n; ++k) {
          const double vkp = v[k + p * n], vkq = v[k + q * n];
          v[k + p * n] = c * vkp - sn * vkq;
          v[k + q * n] = sn * vkp + c * vkq;
        }
      }
    }
  }
}

void DisturbanceObserver::Reset(const Eigen::VectorXd& qd0) {
  rho_hat_.setZero();
  z_.setZero();
  qd_prev_ = qd0;
  first_ = true;
  have_v_ = false;
}

const Eigen::VectorXd& DisturbanceObserver::Update(const Eigen::MatrixXd& M,
                                                   const Eigen::VectorXd& h,
                                                   const Eigen::VectorXd& qd,
                                                   const Eigen::VectorXd& tau_prev, double c,
                                                   double dt, Method method) {
  if (!(dt > 0)) return rho_hat_;  // no time elapsed: nothing to integrate
  if (first_) {                    // no period has elapsed yet: start from rho_hat = 0 (z = -p)
    first_ = false;
    qd_prev_ = qd;
    z_ = -c * qd;
    rho_hat_.setZero();
    return rho_hat_;
  }
  if (method == Method::kEuler) {
    // Eq. 50: z_dot = L (C q_dot + G - tau - p) - L z, L = c M^-1, on the previous state.
    ldlt_.compute(M);
    tmp_ = h - tau_prev - c * qd_prev_ - z_;
    rho_bar_ = ldlt_.solve(tmp_);
    z_ += (dt * c) * rho_bar_;
    rho_hat_ = z_ + c * qd;
  } else {
    tmp_ = qd - qd_prev_;
    rho_bar_.noalias() = M * tmp_;
    rho_bar_ /= dt;
    rho_bar_ += h - tau_prev;
    SymmetricEigen(M);
    // E (rho_hat - rho_bar) as V (exp(-c dt / d) .* (V^T (rho_hat - rho_bar))): two
    // matrix-vector products, E itself is never formed.
    tmp_ = rho_hat_ - rho_bar_;
    z_.noalias() = V_.transpose() * tmp_;
    z_.array() *= (-c * dt * A_.diagonal().array().inverse()).exp();
    rho_hat_ = rho_bar_;
    rho_hat_.noalias() += V_ * z_;
    z_ = rho_hat_ - c * qd;
  }
  qd_prev_ = qd;
  return rho_hat_;
}

}  // namespace armlab::control
