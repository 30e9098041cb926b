// Gaussian RBF layer (Eq. 17): h_j(x) = exp(-|u(x) - c_j|^2 / (2 b^2)), j = 1..k, on the
// scaled input u_i = (x_i - offset_i) * gain_i. The paper's layout is offset 0, gain 1 and
// c_j = c_j 1 (one scalar per node, repeated in every input dimension, linspace(c_min, c_max));
// the project's scales each input to the range the task visits and may place the centres
// anywhere (the columns of a centre matrix).
#pragma once

#include <Eigen/Core>
#include <cmath>

namespace armlab::control {

class RbfLayer {
 public:
  // centres: inputs x nodes, in scaled units. width b > 0.
  void Configure(const Eigen::VectorXd& offset, const Eigen::VectorXd& gain,
                 const Eigen::MatrixXd& centres, double width);
  // The paper's layout: offset 0, gain `scale`, c_j 1 with c = linspace(c_min, c_max, nodes).
  void Configure(int inputs, int nodes, double c_min, double c_max, double width, double scale);
  // Centres c_j 1, c = linspace(c_min, c_max, nodes) (the midpoint when nodes = 1).
  static Eigen::MatrixXd DiagonalCentres(int inputs, int nodes, double c_min, double c_max);
  // Mean distance between consecutive centres (columns), in scaled units; 0 for one node.
  static double MeanSpacing(const Eigen::MatrixXd& centres);

  int nodes() const { return static_cast<int>(centres_.cols()); }
  int inputs() const { return static_cast<int>(centres_.rows()); }
  double width() const { return width_; }
  const Eigen::MatrixXd& centres() const { return centres_; }
  // u(x), the scaled input, into `u` (inputs() entries). Allocation-free.
  template <typename Derived, typename Out>
  void Scale(const Eigen::MatrixBase<Derived>& x, Eigen::MatrixBase<Out>& u) const {
    u = (x - offset_).cwiseProduct(gain_);
  }
  // phi(x); x has inputs() entries. Allocation-free.
  template <typename Derived>
  const Eigen::VectorXd& Evaluate(const Eigen::MatrixBase<Derived>& x) {
    Scale(x, u_);
    const double inv = 1.0 / (2.0 * width_ * width_);
    for (int j = 0; j < nodes(); ++j) {
      phi_[j] = std::exp(-(u_ - centres_.col(j)).squaredNorm() * inv);
    }
    return phi_;
  }
  const Eigen::VectorXd& phi() const { return phi_; }
  // Same input map, centres and width (then Evaluate gives the same phi for the same x).
  bool SameLayout(const RbfLayer& o) const {
    return width_ == o.width_ && offset_.size() == o.offset_.size() &&
           gain_.size() == o.gain_.size() && centres_.rows() == o.centres_.rows() &&
           centres_.cols() == o.centres_.cols() && offset_ == o.offset_ && gain_ == o.gain_ &&
           centres_ == o.centres_;
  }

 private:
  double width_ = 1;
  Eigen::VectorXd offset_, gain_, u_, phi_;
  Eigen::MatrixXd centres_;
};

}  // namespace armlab::control
