#include "control/disturbance_observer.h"

#include <cmath>

namespace armlab::control {

void DisturbanceObserver::Resize(int n) {
  rho_hat_.setZero(n);
  qd_prev_.setZero(n);
  rho_bar_.setZero(n);
  tmp_.setZero(n);
  z_.setZero(n);
  E_.setZero(n, n);
  eig_ = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(n);
  ldlt_ = Eigen::LDLT<Eigen::MatrixXd>(n);
  first_ = true;
}

void DisturbanceObserver::Reset(const Eigen::VectorXd& qd0) {
  rho_hat_.setZero();
  z_.setZero();
  qd_prev_ = qd0;
  first_ = true;
}

const Eigen::VectorXd& DisturbanceObserver::Update(const Eigen::MatrixXd& M,
                                                   const Eigen::VectorXd& h,
                                                   const Eigen::VectorXd& qd,
                                                   const Eigen::VectorXd& tau_prev, double c,
                                                   double dt, Method method) {
  if (first_) {  // no period has elapsed yet: start from rho_hat = 0 (z = -p)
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
    eig_.compute(M);
    tmp_ = (-c * dt * eig_.eigenvalues().array().inverse()).exp().matrix();
    E_.noalias() = eig_.eigenvectors() * tmp_.asDiagonal() * eig_.eigenvectors().transpose();
    tmp_ = rho_hat_ - rho_bar_;
    rho_hat_ = rho_bar_;
    rho_hat_.noalias() += E_ * tmp_;
    z_ = rho_hat_ - c * qd;
  }
  qd_prev_ = qd;
  return rho_hat_;
}

}  // namespace armlab::control
