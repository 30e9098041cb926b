#include "control/controllers.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace armlab::control {

namespace {
bool IsPaper(const std::string& gain_set) {
  if (gain_set == "paper") return true;
  if (gain_set == "default") return false;
  throw std::invalid_argument("unknown gain set '" + gain_set + "' (expected default, paper)");
}
double Sign(double v) { return (v > 0) - (v < 0); }
}  // namespace

// ----------------------------------------------------------------------------------------------
ControllerBase::ControllerBase(std::string name, const ArmModel& nominal,
                               const std::string& gain_set)
    : name_(std::move(name)), model_(nominal), data_(nominal), n_(nominal.dof()) {
  if (IsPaper(gain_set)) {
    g_ = CommonGains{};  // Lambda 15, eps_N 2, b_d 0.1, c 60, sign(r), unscaled; K_v 10 (not
                         // given by the paper)
  } else {
    // The project's defaults (designed in tests/control/sim on the paper scenario, see
    // docs in controllers.h): inertia-scaled gains, a boundary layer, exact NDO.
    g_.lambda = 100;
    g_.kv = 200;
    g_.eps_n = 2;
    g_.b_d = 0.1;
    g_.phi = 0.02;
    g_.inertia_scale = 1;
    g_.ndo_c = 150;
  }
  const int n = n_;
  for (Eigen::VectorXd* v :
       {&e_, &ed_, &r_, &xi1_, &xi2_, &s_, &robust_, &tau_, &tau_prev_, &h_, &tmp_, &G_, &kr_})
    v->setZero(n);
  effort_ = nominal.EffortLimits();
  M_.setZero(n, n);
  C_.setZero(n, n);
  ndo_.Resize(n);
  for (Eigen::VectorXd* v : {&diag_.r, &diag_.rho_hat, &diag_.f_hat, &diag_.f_true_nominal})
    v->setZero(n);
}

void ControllerBase::Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) {
  (void)q0;
  tau_.setZero();
  tau_prev_.setZero();
  ndo_.Reset(qd0);
  diag_.r.setZero();
  diag_.rho_hat.setZero();
  diag_.f_hat.setZero();
  diag_.f_true_nominal.setZero();
  diag_.w_norm_M = diag_.w_norm_C = diag_.w_norm_G = diag_.w_norm_F = 0;
  ResetLaw();
}

const Eigen::VectorXd& ControllerBase::Update(const Measured& x, const JointReference& ref,
                                              double dt) {
  const double lambda = g_.lambda;
  e_ = ref.q - x.q;  // e = q_d - q (paper-notes)
  ed_ = ref.qd - x.qd;
  r_ = ed_ + lambda * e_;         // Eq. 14
  xi1_ = ref.qdd + lambda * ed_;  // Eq. 33
  xi2_ = ref.qd + lambda * e_;
  M_ = MassMatrix(model_, data_, x.q);
  C_ = CoriolisMatrix(model_, data_, x.q, x.qd);
  G_ = GravityTorques(model_, data_, x.q);
  if (g_.inertia_scale != 0) {
    s_ = M_.diagonal();
  } else {
    s_.setOnes();
  }
  const double k_rob = g_.eps_n + g_.b_d;  // v = -(eps_N + b_d) sw(r), Eq. 24
  for (int i = 0; i < n_; ++i) {
    tmp_[i] = k_rob * (g_.phi > 0 ? std::clamp(r_[i] / g_.phi, -1.0, 1.0) : Sign(r_[i]));
  }
  if (g_.inertia_scale != 0) {  // in acceleration units: K_v M r, M v
    kr_.noalias() = M_ * r_;
    kr_ *= g_.kv;
    robust_.noalias() = M_ * tmp_;
  } else {
    kr_ = g_.kv * r_;
    robust_ = tmp_;
  }
  const bool ndo = UsesNdo();
  if (ndo) {
    h_.noalias() = C_ * x.qd;
    h_ += G_;
    ndo_.Update(M_, h_, x.qd, tau_prev_, g_.ndo_c, dt,
                g_.ndo_method != 0 ? DisturbanceObserver::Method::kEuler
                                   : DisturbanceObserver::Method::kExact);
  }
  diag_.f_true_nominal.noalias() = M_ * xi1_;  // f(x) of Eq. 16 on the nominal model, no F
  diag_.f_true_nominal.noalias() += C_ * xi2_;
  diag_.f_true_nominal += G_;
  Law(x, ref, dt);
  if (ndo) tau_ -= ndo_.rho_hat();  // Eq. 51
  diag_.saturated = g_.tau_limit > 0 && tau_.cwiseAbs().maxCoeff() > g_.tau_limit;
  if (g_.tau_limit > 0) tau_ = tau_.cwiseMax(-g_.tau_limit).cwiseMin(g_.tau_limit);
  if (g_.effort_limit != 0) tau_ = tau_.cwiseMax(-effort_).cwiseMin(effort_);
  tau_prev_ = tau_;
  diag_.r = r_;
  if (ndo) {
    diag_.rho_hat = ndo_.rho_hat();
  } else {
    diag_.rho_hat.setZero();
  }
  return tau_;
}

std::vector<ParamInfo> ControllerBase::Params() {
  return {
      {"lambda", &g_.lambda, 0.1, 500, "sliding surface slope Lambda (1/s), Eq. 14", true},
      {"kv", &g_.kv, 0, 2000, "K_v: gain on r (N m s/rad; 1/s when inertia-scaled)"},
      {"eps_n", &g_.eps_n, 0, 20, "eps_N: bound of the approximation error (robust term)"},
      {"b_d", &g_.b_d, 0, 5, "b_d: disturbance bound in the robust term"},
      {"phi", &g_.phi, 0, 10, "boundary layer of sat(r/phi) (rad/s); 0 = sign(r)"},
      {"inertia_scale", &g_.inertia_scale, 0, 1,
       "1: K_v, robust gain, learning rates multiplied by M_nominal,ii"},
      {"ndo_on", &g_.ndo_on, 0, 1, "1: subtract the disturbance observer's estimate"},
      {"ndo_c", &g_.ndo_c, 0.1, 1000, "NDO gain c (L = c M^-1, p = c q_dot), Eq. 50", true},
      {"ndo_method", &g_.ndo_method, 0, 1, "NDO discretization: 0 exact, 1 forward Euler"},
      {"tau_limit", &g_.tau_limit, 0, 200, "torque clamp |tau_i| (N m); 0 = none"},
      {"effort_limit", &g_.effort_limit, 0, 1, "1: clamp |tau_i| at the URDF's effort limit"},
  };
}

// ----------------------------------------------------------------------------------------------
ComputedTorque::ComputedTorque(const ArmModel& m, const std::string& gs)
    : ControllerBase("ctc", m, gs) {
  g_.ndo_on = 0;
}

void ComputedTorque::Law(const Measured& x, const JointReference&, double) {
  tmp_ = xi1_ + g_.kv * r_;  // qdd_d + (Lambda + kv) e_dot + kv Lambda e
  tau_.noalias() = M_ * tmp_;
  tau_.noalias() += C_ * x.qd;
  tau_ += G_;
}

// ----------------------------------------------------------------------------------------------
SlidingMode::SlidingMode(const std::string& name, const ArmModel& m, const std::string& gs,
                         bool ndo)
    : ControllerBase(name, m, gs) {
  g_.ndo_on = ndo ? 1 : 0;
  if (!ndo) g_.phi = 0;  // SMC(sign)
}

void SlidingMode::Law(const Measured&, const JointReference&, double) {
  tau_.noalias() = M_ * xi1_;  // nominal equivalent control: f_nominal(x)
  tau_.noalias() += C_ * xi2_;
  tau_ += G_;
  diag_.f_hat = tau_;
  tau_ += kr_ + robust_;
}

// ----------------------------------------------------------------------------------------------
PdNdo::PdNdo(const ArmModel& m, const std::string& gs) : ControllerBase("pd_ndo", m, gs) {}

void PdNdo::Law(const Measured&, const JointReference&, double) { tau_ = kr_ + G_; }

// ----------------------------------------------------------------------------------------------
FuzzySlidingMode::FuzzySlidingMode(const ArmModel& m, const std::string& gs)
    : ControllerBase("fa_smc", m, gs) {
  g_.ndo_on = 0;
  ResetLaw();
}

void FuzzySlidingMode::ResetLaw() {
  theta_.setZero(kMf * kMf, n_);
  xi_.setZero(kMf * kMf);
  diag_.w_norm_F = 0;
}

void FuzzySlidingMode::Law(const Measured& x, const JointReference&, double dt) {
  double mu_q[kMf], mu_qd[kMf];
  for (int i = 0; i < n_; ++i) {
    const double uq = x.q[i] / q_range_, uqd = x.qd[i] / qd_range_;
    for (int a = 0; a < kMf; ++a) {
      const double c = a - (kMf - 1) / 2.0;  // centres -2..2, unit width
      mu_q[a] = std::exp(-0.5 * (uq - c) * (uq - c));
      mu_qd[a] = std::exp(-0.5 * (uqd - c) * (uqd - c));
    }
    double sum = 0;
    for (int a = 0; a < kMf; ++a)
      for (int b = 0; b < kMf; ++b) sum += (xi_[a * kMf + b] = mu_q[a] * mu_qd[b]);
    xi_ /= std::max(sum, 1e-300);
    const double f_hat = theta_.col(i).dot(xi_);
    diag_.f_hat[i] = f_hat;
    tau_[i] = f_hat + kr_[i] + robust_[i];
    theta_.col(i) += (dt * gamma_ * s_[i] * r_[i]) * xi_;
    theta_.col(i) /= 1.0 + dt * k_emod_ * gamma_ * std::abs(r_[i]);
  }
  diag_.w_norm_F = theta_.norm();
}

std::vector<ParamInfo> FuzzySlidingMode::Params() {
  auto p = ControllerBase::Params();
  p.push_back({"fz_gamma", &gamma_, 0, 1e5, "fuzzy adaptation rate gamma"});
  p.push_back({"fz_k", &k_emod_, 0, 10, "e-modification of the fuzzy weights"});
  p.push_back({"fz_q_range", &q_range_, 0.01, 10, "membership spacing on q_i (rad)"});
  p.push_back({"fz_qd_range", &qd_range_, 0.01, 10, "membership spacing on q_dot_i (rad/s)"});
  return p;
}

// ----------------------------------------------------------------------------------------------
RbfNdo::RbfNdo(const ArmModel& m, const std::string& gs) : ControllerBase("rbf_ndo", m, gs) {
  if (!IsPaper(gs)) {
    width_ = 1.0;
    in_scale_ = 1.0;
    F_M_ = F_C_ = F_G_ = F_F_ = 5;
    k_M_ = k_C_ = k_G_ = k_F_ = 0.01;
    prior_ = 1;
    if (m.dof() > 6) {
      // The real 7-joint arm (assets/r7f_right_arm.urdf): its 10 N m effort limits saturate
      // under the paper's disturbances, and the weights wind up on the saturated error (F 5,
      // k 0.01 drift to 0.2 m RMS on real_arm_spiral). Slower learning and a strong
      // e-modification keep them bounded: F 3, k 5 measured 0.04 mm RMS there (docs/real-arm.md).
      F_M_ = F_C_ = F_G_ = F_F_ = 3;
      k_M_ = k_C_ = k_G_ = k_F_ = 5;
    }
  }
  const int n = n_;
  Mhat_.setZero(n, n);
  Chat_.setZero(n, n);
  R_.setZero(n, n);
  Ghat_.setZero(n);
  Fhat_.setZero(n);
  f_hat_.setZero(n);
  qqd_.setZero(2 * n);
  rs_.setZero(n);
  ResetLaw();
}

void RbfNdo::ResetLaw() {
  const int n = n_;
  const int k = std::max(1, static_cast<int>(std::lround(nodes_)));
  lm_.Configure(n, k, c_min_, c_max_, width_, in_scale_);
  lc_.Configure(2 * n, k, c_min_, c_max_, width_, in_scale_);
  lg_.Configure(n, k, c_min_, c_max_, width_, in_scale_);
  lf_.Configure(n, k, c_min_, c_max_, width_, in_scale_);
  W_M_.setZero(k, n * n);
  W_C_.setZero(k, n * n);
  W_G_.setZero(k, n);
  W_F_.setZero(k, n);
}

void RbfNdo::Law(const Measured& x, const JointReference&, double dt) {
  const int n = n_;
  qqd_.head(n) = x.q;
  qqd_.tail(n) = x.qd;
  const Eigen::VectorXd& pM = lm_.Evaluate(x.q);
  const Eigen::VectorXd& pC = lc_.Evaluate(qqd_);
  const Eigen::VectorXd& pG = lg_.Evaluate(x.q);
  const Eigen::VectorXd& pF = lf_.Evaluate(x.qd);
  Eigen::Map<Eigen::VectorXd>(Mhat_.data(), n * n).noalias() = W_M_.transpose() * pM;  // Eq. 34
  Eigen::Map<Eigen::VectorXd>(Chat_.data(), n * n).noalias() = W_C_.transpose() * pC;
  Ghat_.noalias() = W_G_.transpose() * pG;
  Fhat_.noalias() = W_F_.transpose() * pF;
  f_hat_.noalias() = Mhat_ * xi1_;  // Eq. 35
  f_hat_.noalias() += Chat_ * xi2_;
  f_hat_ += Ghat_ + Fhat_;
  if (prior_ != 0) f_hat_ += diag_.f_true_nominal;
  tau_ = f_hat_ + kr_ + robust_;  // Eq. 24
  diag_.f_hat = f_hat_;
  // Eq. 36 with e-modification; the gradient term explicit, the decay implicit.
  rs_ = s_.cwiseProduct(r_);
  const double nr = r_.norm();
  R_.noalias() = rs_ * xi1_.transpose();
  W_M_.noalias() += (dt * F_M_) * pM * Eigen::Map<const Eigen::RowVectorXd>(R_.data(), n * n);
  W_M_ /= 1.0 + dt * k_M_ * F_M_ * nr;
  R_.noalias() = rs_ * xi2_.transpose();
  W_C_.noalias() += (dt * F_C_) * pC * Eigen::Map<const Eigen::RowVectorXd>(R_.data(), n * n);
  W_C_ /= 1.0 + dt * k_C_ * F_C_ * nr;
  W_G_.noalias() += (dt * F_G_) * pG * rs_.transpose();
  W_G_ /= 1.0 + dt * k_G_ * F_G_ * nr;
  W_F_.noalias() += (dt * F_F_) * pF * rs_.transpose();
  W_F_ /= 1.0 + dt * k_F_ * F_F_ * nr;
  diag_.w_norm_M = W_M_.norm();
  diag_.w_norm_C = W_C_.norm();
  diag_.w_norm_G = W_G_.norm();
  diag_.w_norm_F = W_F_.norm();
}

std::vector<ParamInfo> RbfNdo::Params() {
  auto p = ControllerBase::Params();
  p.push_back({"nodes", &nodes_, 1, 50, "hidden nodes per network", false, true});
  p.push_back({"c_min", &c_min_, -10, 0, "first node centre", false, true});
  p.push_back({"c_max", &c_max_, 0, 10, "last node centre", false, true});
  p.push_back({"width", &width_, 0.01, 100, "Gaussian width b, Eq. 17", true, true});
  p.push_back({"in_scale", &in_scale_, 0.01, 100, "network input scaling", true, true});
  p.push_back({"F_M", &F_M_, 0, 1e4, "learning rate of the M network, Eq. 36"});
  p.push_back({"F_C", &F_C_, 0, 1e4, "learning rate of the C network"});
  p.push_back({"F_G", &F_G_, 0, 1e4, "learning rate of the G network"});
  p.push_back({"F_F", &F_F_, 0, 1e4, "learning rate of the F network"});
  p.push_back({"k_M", &k_M_, 0, 10, "e-modification k_M", false});
  p.push_back({"k_C", &k_C_, 0, 10, "e-modification k_C", false});
  p.push_back({"k_G", &k_G_, 0, 10, "e-modification k_G", false});
  p.push_back({"k_F", &k_F_, 0, 10, "e-modification k_F", false});
  p.push_back({"prior", &prior_, 0, 1, "1: nominal model added to f_hat (residual learning)"});
  return p;
}

// ----------------------------------------------------------------------------------------------
std::vector<std::string> ControllerNames() {
  return {"rbf_ndo", "smc_ndo", "smc_sign", "pd_ndo", "fa_smc", "ctc"};
}

std::unique_ptr<Controller> MakeController(const std::string& name, const ArmModel& nominal,
                                           const std::string& gain_set) {
  IsPaper(gain_set);
  if (name == "rbf_ndo") return std::make_unique<RbfNdo>(nominal, gain_set);
  if (name == "smc_ndo") return std::make_unique<SlidingMode>("smc_ndo", nominal, gain_set, true);
  if (name == "smc_sign")
    return std::make_unique<SlidingMode>("smc_sign", nominal, gain_set, false);
  if (name == "pd_ndo") return std::make_unique<PdNdo>(nominal, gain_set);
  if (name == "fa_smc") return std::make_unique<FuzzySlidingMode>(nominal, gain_set);
  if (name == "ctc") return std::make_unique<ComputedTorque>(nominal, gain_set);
  throw std::invalid_argument("unknown controller '" + name +
                              "' (expected rbf_ndo, smc_ndo, smc_sign, pd_ndo, fa_smc, ctc)");
}

}  // namespace armlab::control
