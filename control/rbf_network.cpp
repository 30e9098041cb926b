#include "control/rbf_network.h"

namespace armlab::control {

void RbfLayer::Configure(const Eigen::VectorXd& offset, const Eigen::VectorXd& gain,
                         const Eigen::MatrixXd& centres, double width) {
  offset_ = offset;
  gain_ = gain;
  centres_ = centres;
  width_ = width;
  u_.setZero(centres.rows());
  phi_.setZero(centres.cols());
}

void RbfLayer::Configure(int inputs, int nodes, double c_min, double c_max, double width,
                         double scale) {
  Configure(Eigen::VectorXd::Zero(inputs), Eigen::VectorXd::Constant(inputs, scale),
            DiagonalCentres(inputs, nodes, c_min, c_max), width);
}

Eigen::MatrixXd RbfLayer::DiagonalCentres(int inputs, int nodes, double c_min, double c_max) {
  Eigen::VectorXd c = Eigen::VectorXd::Constant(1, 0.5 * (c_min + c_max));
  if (nodes > 1) c = Eigen::VectorXd::LinSpaced(nodes, c_min, c_max);
  return Eigen::VectorXd::Ones(inputs) * c.transpose();
}

double RbfLayer::MeanSpacing(const Eigen::MatrixXd& centres) {
  if (centres.cols() < 2) return 0.0;
  double sum = 0;
  for (Eigen::Index j = 1; j < centres.cols(); ++j) {
    sum += (centres.col(j) - centres.col(j - 1)).norm();
  }
  return sum / static_cast<double>(centres.cols() - 1);
}

}  // namespace armlab::control
