// Gaussian RBF layer (Eq. 17): h_j(x) = exp(-|s x - c_j 1|^2 / (2 b^2)), j = 1..k.
// As in the paper every node's centre is one scalar c_j repeated in every input dimension
// (c = linspace(c_min, c_max, k)); s is an input scaling (1 in the paper).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace armlab::control {

class RbfLayer {
 public:
  void Configure(int inputs, int nodes, double c_min, double c_max, double width, double scale);
  int nodes() const { return static_cast<int>(centres_.size()); }
  int inputs() const { return inputs_; }
  // phi(x); x has inputs() entries. Allocation-free.
  template <typename Derived>
  const Eigen::VectorXd& Evaluate(const Eigen::MatrixBase<Derived>& x) {
    const double inv = 1.0 / (2.0 * width_ * width_);
    for (int j = 0; j < nodes(); ++j) {
      phi_[j] = std::exp(-(scale_ * x.array() - centres_[j]).square().sum() * inv);
    }
    return phi_;
  }
  const Eigen::VectorXd& phi() const { return phi_; }

 private:
  int inputs_ = 0;
  double width_ = 1, scale_ = 1;
  Eigen::VectorXd centres_, phi_;
};

}  // namespace armlab::control
