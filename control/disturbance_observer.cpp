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

namespace {

// The Jacobi sweeps on raw column-major n x n arrays (A symmetric, both triangles kept), with n
// a compile-time constant where N > 0 (the arms' 6 and 7 joints: the compiler unrolls the
// rotations' loops and the indices are constants) and the runtime n otherwise. For this size
// Eigen's generic JacobiRotation application costs several times the arithmetic.
template <int N>
void JacobiSweeps(double* a, double* v, int n_runtime, double rel_tol) {
  const int n = N > 0 ? N : n_runtime;
  // Relative convergence (M is SPD): |a_pq| <= rel_tol sqrt(a_pp a_qq). A residual of that
  // size changes E = f(A), f(d) = exp(-c dt / d), by |a_pq| |f[d_p, d_q]| <= rel_tol / e for
  // close d_p, d_q and less for distant ones, whatever c, dt and the scale of M: the light
  // wrist modes are resolved as finely as the shoulder's. Squared, so that the test costs no
  // square root (it runs for every pair of every sweep).
  const double tol2 = rel_tol * rel_tol;
  auto small = [&](int p, int q) {
    const double apq = a[p + q * n];
    return apq * apq <= tol2 * std::abs(a[p + p * n] * a[q + q * n]);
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
        // the first sweep) t = 1 / (2 theta) and c = 1 - t^2 / 2 to within 1e-17 relative,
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

// Warm start A = V^T M V, symmetrised; fixed-size products where N > 0.
template <int N>
void WarmStart(const Eigen::MatrixXd& M, const Eigen::MatrixXd& V, Eigen::MatrixXd& T,
               Eigen::MatrixXd& A) {
  if constexpr (N > 0) {
    using Mat = Eigen::Matrix<double, N, N>;
    const Eigen::Map<const Mat> m(M.data()), v(V.data());
    Eigen::Map<Mat> t(T.data()), a(A.data());
    t.noalias() = m * v;
    a.noalias() = v.transpose() * t;
  } else {
    T.noalias() = M * V;
    A.noalias() = V.transpose() * T;
  }
  const Eigen::Index n = M.rows();
  for (Eigen::Index p = 0; p < n; ++p)
    for (Eigen::Index q = p + 1; q < n; ++q) A(p, q) = A(q, p) = 0.5 * (A(p, q) + A(q, p));
}

// rho_hat = rho_bar + V (exp(-c dt / d) .* (V^T x)), x = rho_hat_prev - rho_bar, d = diag(A);
// fixed-size products where N > 0. z is scratch.
template <int N>
void ApplyE(const Eigen::MatrixXd& V, const Eigen::MatrixXd& A, double c_dt,
            const Eigen::VectorXd& x, Eigen::VectorXd& z, const Eigen::VectorXd& rho_bar,
            Eigen::VectorXd& rho_hat) {
  if constexpr (N > 0) {
    using Mat = Eigen::Matrix<double, N, N>;
    using Vec = Eigen::Matrix<double, N, 1>;
    const Eigen::Map<const Mat> v(V.data());
    Eigen::Map<Vec> zz(z.data());
    zz.noalias() = v.transpose() * Eigen::Map<const Vec>(x.data());
    zz.array() *= (-c_dt * A.diagonal().array().inverse()).exp();
    Eigen::Map<Vec>(rho_hat.data()) = Eigen::Map<const Vec>(rho_bar.data()) + v * zz;
  } else {
    z.noalias() = V.transpose() * x;
    z.array() *= (-c_dt * A.diagonal().array().inverse()).exp();
    rho_hat = rho_bar;
    rho_hat.noalias() += V * z;
  }
}

}  // namespace

// Cyclic Jacobi: M = V diag(A) V^T in place (allocation-free, unlike Eigen's
// SelfAdjointEigenSolver, and accurate for the small eigenvalues of the wrist). Warm: starts
// from A = V^T M V with the previous V.
void DisturbanceObserver::SymmetricEigen(const Eigen::MatrixXd& M) {
  const int n = static_cast<int>(M.rows());
  const bool warm = warm_ && have_v_ && ++since_cold_ < kColdEvery;
  if (warm) {
    if (n == 6) {
      WarmStart<6>(M, V_, T_, A_);
    } else if (n == 7) {
      WarmStart<7>(M, V_, T_, A_);
    } else {
      WarmStart<0>(M, V_, T_, A_);
    }
  } else {
    A_ = M;
    V_.setIdentity();
    since_cold_ = 0;
  }
  have_v_ = true;
  if (n == 6) {
    JacobiSweeps<6>(A_.data(), V_.data(), n, kRelTol);
  } else if (n == 7) {
    JacobiSweeps<7>(A_.data(), V_.data(), n, kRelTol);
  } else {
    JacobiSweeps<0>(A_.data(), V_.data(), n, kRelTol);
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
    const int n = static_cast<int>(M.rows());
    if (n == 6) {
      ApplyE<6>(V_, A_, c * dt, tmp_, z_, rho_bar_, rho_hat_);
    } else if (n == 7) {
      ApplyE<7>(V_, A_, c * dt, tmp_, z_, rho_bar_, rho_hat_);
    } else {
      ApplyE<0>(V_, A_, c * dt, tmp_, z_, rho_bar_, rho_hat_);
    }
    z_ = rho_hat_ - c * qd;
  }
  qd_prev_ = qd;
  return rho_hat_;
}

// State: rho_hat, z, qd_prev (n each), V and A (n x n), have_v, since_cold, first.
size_t DisturbanceObserver::StateSize() const {
  const size_t n = static_cast<size_t>(rho_hat_.size());
  return 3 * n + 2 * n * n + 3;
}

void DisturbanceObserver::SaveState(double* out) const {
  const Eigen::Index n = rho_hat_.size();
  for (const Eigen::VectorXd* v : {&rho_hat_, &z_, &qd_prev_}) {
    std::copy(v->data(), v->data() + n, out);
    out += n;
  }
  for (const Eigen::MatrixXd* m : {&V_, &A_}) {
    std::copy(m->data(), m->data() + n * n, out);
    out += n * n;
  }
  out[0] = have_v_ ? 1.0 : 0.0;
  out[1] = static_cast<double>(since_cold_);
  out[2] = first_ ? 1.0 : 0.0;
}

void DisturbanceObserver::RestoreState(const double* in) {
  const Eigen::Index n = rho_hat_.size();
  for (Eigen::VectorXd* v : {&rho_hat_, &z_, &qd_prev_}) {
    std::copy(in, in + n, v->data());
    in += n;
  }
  for (Eigen::MatrixXd* m : {&V_, &A_}) {
    std::copy(in, in + n * n, m->data());
    in += n * n;
  }
  have_v_ = in[0] != 0.0;
  since_cold_ = static_cast<int>(in[1]);
  first_ = in[2] != 0.0;
}

}  // namespace armlab::control
