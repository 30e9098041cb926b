#include "control/rbf_network.h"

namespace armlab::control {

void RbfLayer::Configure(int inputs, int nodes, double c_min, double c_max, double width,
                         double scale) {
  inputs_ = inputs;
  width_ = width;
  scale_ = scale;
  if (nodes > 1) {
    centres_ = Eigen::VectorXd::LinSpaced(nodes, c_min, c_max);
  } else {
    centres_ = Eigen::VectorXd::Constant(1, 0.5 * (c_min + c_max));
  }
  phi_.setZero(nodes);
}

}  // namespace armlab::control
