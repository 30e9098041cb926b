// The controllers behind MakeController() (controller.h). All share the sliding variable
//   e = q_d - q,  r = e_dot + Lambda e,  xi_1 = qdd_d + Lambda e_dot,  xi_2 = qd_d + Lambda e
// (paper-notes sign convention), the robust term v = (eps_N + b_d) sw(r) with sw = sign, or
// sat(r / phi) when phi > 0, and the NDO of disturbance_observer.h on the nominal model.
//
// Inertia scaling (the project's "default" gains; off in the "paper" set): with
// inertia_scale = 1 the feedback is K_v M_n(q) r and the robust term M_n(q) v (gains in
// acceleration units, so M_n r_dot = -K_v M_n r gives every mode the bandwidth K_v), and the
// learning rates of row i are multiplied by s_i = M_n,ii(q). The 1e-4 kg m^2 wrist then gets
// the same closed-loop bandwidth as the shoulder instead of being kicked by ~14 rad/s per
// period (paper-notes).
//
// The controllers are declared and defined here, each gain where its law uses it: a gain is a
// member, its declaration in its class's Params() (name, kind, group, range, unit, help) and its
// use in Law(), all in this file (issue 23). Only MakeController() (controller.h) leaves it.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "control/controller.h"
#include "control/disturbance_observer.h"
#include "control/rbf_network.h"
#include "engine/model/dynamics.h"

namespace armlab::control {

struct CommonGains {
  double lambda = 15;           // Lambda (1/s), Eq. 14
  double kv = 10;               // K_v (N m s/rad, or 1/s when inertia-scaled)
  double eps_n = 2, b_d = 0.1;  // robust term (N m, or rad/s^2 when inertia-scaled)
  double phi = 0;               // boundary layer (rad/s); 0 = sign(r)
  double inertia_scale = 0;     // 1: gains multiplied by M_nominal,ii
  double ndo_on = 1;            // 1: subtract the NDO estimate
  double ndo_c = 60;            // NDO gain c (L = c M^-1, p = c q_dot)
  double ndo_method = 0;        // 0 exact per period, 1 forward Euler on Eq. 50
  double tau_limit = 0;         // |tau_i| clamp (N m); 0 = none
  double effort_limit = 1;      // 1: |tau_i| clamped at the URDF's <limit effort> of joint i
};

// Shared state and the common parts of Update().
class ControllerBase : public Controller {
 public:
  ControllerBase(std::string name, const ArmModel& nominal, const std::string& gain_set);
  std::string Name() const override { return name_; }
  void Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) override;
  const Eigen::VectorXd& Update(const Measured& x, const JointReference& ref, double dt) override;
  const Diagnostics& diagnostics() const override { return diag_; }
  std::vector<ParamInfo> Params() override;
  const double* SurfaceSlope() const override { return &g_.lambda; }
  CommonGains& gains() { return g_; }
  // The last command, the observer, the held diagnostics, then the law's own (LawState*).
  size_t StateSize() const override;
  void SaveState(double* out) const override;
  bool RestoreState(const double* in, size_t size) override;

 protected:
  // The derived law's own state (weights, adaptive parameters); none by default.
  virtual size_t LawStateSize() const { return 0; }
  virtual void SaveLawState(double* out) const { (void)out; }
  virtual void RestoreLawState(const double* in) { (void)in; }
  // Fills tau_ from the quantities computed by Update (e_, ed_, r_, xi1_, xi2_, M_, G_,
  // h_ = C q_dot + G, diag_.f_true_nominal = M xi1 + C xi2 + G, s_, kr_ = K_v r,
  // robust_ = v, rho_hat). Allocation-free.
  virtual void Law(const Measured& x, const JointReference& ref, double dt) = 0;
  virtual void ResetLaw() {}
  // Every controller has the observer; ndo_on switches it (off: rho_hat = 0, not subtracted).
  bool UsesNdo() const { return g_.ndo_on != 0; }
  virtual bool UsesCoriolis() const { return true; }

  std::string name_;
  // The controller's own copy of its nominal model, so that a temporary argument
  // (MakeController(name, ScaleInertia(arm, 1.5))) does not dangle.
  std::shared_ptr<const ArmModel> nominal_;
  const ArmModel& model_;
  ArmData data_;
  int n_;
  CommonGains g_;
  Eigen::VectorXd e_, ed_, r_, xi1_, xi2_, s_, robust_, kr_, tau_, tau_prev_, h_, tmp_;
  Eigen::MatrixXd M_;
  Eigen::VectorXd G_;
  Eigen::VectorXd effort_;  // the model's effort limits (+inf where none)
  DisturbanceObserver ndo_;
  bool ndo_was_on_ = false;
  Diagnostics diag_;
};

// ctc: tau = M (xi_1 + kv r) + C q_dot + G, i.e. qdd_cmd = qdd_d + (Lambda + kv) e_dot +
// kv Lambda e, on the model it is given (the caller passes the exact one). No NDO by default.
class ComputedTorque : public ControllerBase {
 public:
  ComputedTorque(const ArmModel& m, const std::string& gs);

 protected:
  void Law(const Measured& x, const JointReference& ref, double dt) override;
};

// smc_ndo: nominal equivalent control + K_v r + robust - rho_hat;
// smc_sign: the same without the NDO (sign(r) by default).
class SlidingMode : public ControllerBase {
 public:
  SlidingMode(const std::string& name, const ArmModel& m, const std::string& gs, bool ndo);

 protected:
  void Law(const Measured& x, const JointReference& ref, double dt) override;
};

// pd_ndo: K_v r (a PD: K_p = K_v Lambda, K_d = K_v) + G_nominal - rho_hat.
class PdNdo : public ControllerBase {
 public:
  PdNdo(const ArmModel& m, const std::string& gs);

 protected:
  void Law(const Measured& x, const JointReference& ref, double dt) override;
  bool UsesCoriolis() const override { return false; }
};

// fa_smc, adaptive fuzzy sliding mode (the paper plots it without defining it; this is the
// classic model-free one of Wang / Liu): for each joint i a fuzzy system with inputs
// (q_i, q_dot_i), 5 Gaussian memberships each (centres -2..2 times the input's range, product
// inference, centre-average defuzzification: normalized basis xi_i, 25 rules) approximates
// the joint's share of f(x): f_hat_i = theta_i^T xi_i(q_i, q_dot_i);
//   tau_i = f_hat_i + K_v r_i + v_i,   theta_i_dot = gamma s_i r_i xi_i - k gamma |r_i| theta_i.
// No NDO by default (ndo_on = 0); ndo_on = 1 subtracts rho_hat as in every other controller.
class FuzzySlidingMode : public ControllerBase {
 public:
  FuzzySlidingMode(const ArmModel& m, const std::string& gs);
  std::vector<ParamInfo> Params() override;

 protected:
  void Law(const Measured& x, const JointReference& ref, double dt) override;
  void ResetLaw() override;
  bool UsesCoriolis() const override { return false; }
  size_t LawStateSize() const override;
  void SaveLawState(double* out) const override;
  void RestoreLawState(const double* in) override;

 private:
  static constexpr int kMf = 5;
  double gamma_ = 50, k_emod_ = 0.01, q_range_ = 1.0, qd_range_ = 1.0;
  Eigen::MatrixXd theta_;  // 25 x n
  Eigen::VectorXd xi_;     // 25
};

// rbf_ndo, the paper's controller (Eqs. 24, 33-36, 50-51):
//   tau = f_hat + K_v r + v - rho_hat,
//   f_hat = M_hat xi_1 + C_hat xi_2 + G_hat + F_hat  [+ the nominal model when prior = 1]
//   M_hat_ij = W_M,ij^T phi_M(q), C_hat_ij = W_C,ij^T phi_C(q, q_dot), G_hat_i = W_G,i^T
//   phi_G(q), F_hat_i = W_F,i^T phi_F(q_dot); weight law Eq. 36 with e-modification:
//   W_dot = F phi (s . r) xi^T - k F |w . r| W (w = s / max s), implicit Euler in the decay.
// Network design (the paper gives only 11 nodes, c = -1:0.2:1 and b = 20): `scaling = 1`
// maps each input to [-1, 1] over the range the task visits (SetOperatingRegion), `centres`
// 0 puts node j at c_j 1 (the paper's diagonal), 1 at k samples of the reference spaced evenly
// in time; `width_spacing` > 0 sets b to that multiple of the mean distance between
// neighbouring centres. `init = 1` starts from the least-squares fit of the networks to the
// nominal M, C, G on the region (F: 0); `learn = 0` freezes the weights; `carry = 1` keeps the
// learned weights across Reset() (a second pass of the task) while the layout is unchanged.
class RbfNdo : public ControllerBase {
 public:
  RbfNdo(const ArmModel& m, const std::string& gs);
  std::vector<ParamInfo> Params() override;
  void KeepLearningAtReset() override { carry_ = 1; }
  void SetOperatingRegion(const Eigen::MatrixXd& q, const Eigen::MatrixXd& qd) override;
  bool LearntModelTerm(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                       const Eigen::VectorXd& xi1, const Eigen::VectorXd& xi2,
                       Eigen::VectorXd* f) override;

 protected:
  void Law(const Measured& x, const JointReference& ref, double dt) override;
  void ResetLaw() override;
  size_t LawStateSize() const override;
  void SaveLawState(double* out) const override;
  void RestoreLawState(const double* in) override;

 private:
  // f_hat of Eqs. 34-35 at (q, qd) into f_out; fills Mhat_, Chat_, Ghat_, Fhat_, qqd_.
  void NetworkTerm(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& xi1,
                   const Eigen::VectorXd& xi2, Eigen::VectorXd* f_out);
  void ConfigureLayers();
  void FitToNominal();

  double nodes_ = 11, c_min_ = -1, c_max_ = 1, width_ = 20, in_scale_ = 1;
  double width_spacing_ = 0, scaling_ = 0, centres_ = 0;
  double F_M_ = 100, F_C_ = 100, F_G_ = 100, F_F_ = 100;
  double k_M_ = 0.01, k_C_ = 0.01, k_G_ = 0.01, k_F_ = 0.01;
  double prior_ = 0;  // 1: f_hat adds the nominal model's f (the networks learn the residual)
  double init_ = 0, learn_ = 1, carry_ = 0;
  static constexpr long kDiagStride = 10;  // err_M, err_C, err_G sampled every 10 ticks
  long diag_tick_ = 0;
  bool same_mg_ = false;  // lm_ and lg_ have the same offsets, gains, centres and width
  Eigen::MatrixXd region_q_, region_qd_;  // n x N samples of the task
  Eigen::VectorXd layout_;                // what the layers were built from (for carry)
  RbfLayer lm_, lc_, lg_, lf_;
  Eigen::MatrixXd W_M_, W_C_, W_G_, W_F_;  // n^2 x k, n^2 x k, n x k, n x k (column per node)
  Eigen::MatrixXd Mhat_, Chat_, R_;
  Eigen::VectorXd Ghat_, Fhat_, f_hat_, qqd_, rs_, cw_;
};

namespace {

// One step of Eq. 36 on a weight matrix W (outputs x nodes, one column per node):
// W <- decay (W + gain out phi^T), the gradient explicit and the e-modification decay implicit,
// in one pass over W; returns ||W|| (the diagnostics' weight norm). out holds W.rows() entries.
double Learn(Eigen::MatrixXd& W, const Eigen::VectorXd& phi, const double* out, double gain,
             double decay) {
  const Eigen::Index rows = W.rows();
  double sum2 = 0.0;  // ||W||^2 of the new weights, in the same pass
  for (Eigen::Index j = 0; j < W.cols(); ++j) {
    const double a = gain * phi[j];
    double* w = W.col(j).data();
    for (Eigen::Index i = 0; i < rows; ++i) {
      w[i] = decay * (w[i] + a * out[i]);
      sum2 += w[i] * w[i];
    }
  }
  return std::sqrt(sum2);
}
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
    : name_(std::move(name)),
      nominal_(std::make_shared<const ArmModel>(nominal)),
      model_(*nominal_),
      data_(*nominal_),
      n_(nominal_->dof()) {
  if (IsPaper(gain_set)) {
    g_ = CommonGains{};   // Lambda 15, eps_N 2, b_d 0.1, c 60, sign(r), unscaled; K_v 10 (not
                          // given by the paper)
    g_.effort_limit = 0;  // the paper's law has no torque clamp
  } else {
    // The project's defaults (designed in tests/control/sim on the paper scenario, see
    // docs at the top of this file): inertia-scaled gains, a boundary layer, exact NDO.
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
  ndo_.Resize(n);
  for (Eigen::VectorXd* v : {&diag_.r, &diag_.rho_hat, &diag_.f_hat, &diag_.f_true_nominal})
    v->setZero(n);
}

void ControllerBase::Reset(const Eigen::VectorXd& q0, const Eigen::VectorXd& qd0) {
  (void)q0;
  tau_.setZero();
  tau_prev_.setZero();
  ndo_.Reset(qd0);
  ndo_was_on_ = UsesNdo();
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
  // One kinematics pass at q shared by M, G, J, FK and the two products with C (never formed).
  if (x.kinematics) {
    AdoptKinematics(data_, *x.kinematics);
    TermsFromKinematics(model_, data_);
  } else {
    ComputeKinematicTerms(model_, data_, x.q);
  }
  M_ = data_.M;
  G_ = data_.G;
  h_ = BiasFromKinematics(model_, data_, x.qd);  // C q_dot + G
  // f(x) of Eq. 16 on the nominal model, no F: M xi1 + C xi2 + G.
  diag_.f_true_nominal = MCGProduct(model_, data_, x.qd, xi2_, xi1_);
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
  if (ndo && !ndo_was_on_) ndo_.Reset(x.qd);  // switched on: start afresh, not from stale state
  ndo_was_on_ = ndo;
  if (ndo) {
    ndo_.Update(M_, h_, x.qd, tau_prev_, g_.ndo_c, dt,
                g_.ndo_method != 0 ? DisturbanceObserver::Method::kEuler
                                   : DisturbanceObserver::Method::kExact);
  }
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

// ---------------------------------------------------------------------------------- state
namespace {
constexpr size_t kBaseScalars = 9;  // ndo_was_on, w_norm x 4, err x 3, saturated
double* Put(const Eigen::MatrixXd& m, double* out) {
  return std::copy(m.data(), m.data() + m.size(), out);
}
double* Put(const Eigen::VectorXd& v, double* out) {
  return std::copy(v.data(), v.data() + v.size(), out);
}
const double* Take(const double* in, Eigen::MatrixXd* m) {
  std::copy(in, in + m->size(), m->data());
  return in + m->size();
}
const double* Take(const double* in, Eigen::VectorXd* v) {
  std::copy(in, in + v->size(), v->data());
  return in + v->size();
}
}  // namespace

size_t ControllerBase::StateSize() const {
  return 6 * static_cast<size_t>(n_) + ndo_.StateSize() + kBaseScalars + LawStateSize();
}

void ControllerBase::SaveState(double* out) const {
  for (const Eigen::VectorXd* v :
       {&tau_, &tau_prev_, &diag_.r, &diag_.rho_hat, &diag_.f_hat, &diag_.f_true_nominal}) {
    out = Put(*v, out);
  }
  ndo_.SaveState(out);
  out += ndo_.StateSize();
  const double scalars[kBaseScalars] = {ndo_was_on_ ? 1.0 : 0.0,
                                        diag_.w_norm_M,
                                        diag_.w_norm_C,
                                        diag_.w_norm_G,
                                        diag_.w_norm_F,
                                        diag_.err_M,
                                        diag_.err_C,
                                        diag_.err_G,
                                        diag_.saturated ? 1.0 : 0.0};
  out = std::copy(scalars, scalars + kBaseScalars, out);
  SaveLawState(out);
}

bool ControllerBase::RestoreState(const double* in, size_t size) {
  if (size != StateSize()) return false;
  for (Eigen::VectorXd* v :
       {&tau_, &tau_prev_, &diag_.r, &diag_.rho_hat, &diag_.f_hat, &diag_.f_true_nominal}) {
    in = Take(in, v);
  }
  ndo_.RestoreState(in);
  in += ndo_.StateSize();
  ndo_was_on_ = in[0] != 0.0;
  diag_.w_norm_M = in[1];
  diag_.w_norm_C = in[2];
  diag_.w_norm_G = in[3];
  diag_.w_norm_F = in[4];
  diag_.err_M = in[5];
  diag_.err_C = in[6];
  diag_.err_G = in[7];
  diag_.saturated = in[8] != 0.0;
  RestoreLawState(in + kBaseScalars);
  return true;
}

size_t FuzzySlidingMode::LawStateSize() const {
  return static_cast<size_t>(theta_.size() + xi_.size());
}
void FuzzySlidingMode::SaveLawState(double* out) const { Put(xi_, Put(theta_, out)); }
void FuzzySlidingMode::RestoreLawState(const double* in) { Take(Take(in, &theta_), &xi_); }

// The weights and the diagnostics' tick (err_M, err_C, err_G are sampled on it).
size_t RbfNdo::LawStateSize() const {
  return static_cast<size_t>(W_M_.size() + W_C_.size() + W_G_.size() + W_F_.size()) + 1;
}
void RbfNdo::SaveLawState(double* out) const {
  out = Put(W_F_, Put(W_G_, Put(W_C_, Put(W_M_, out))));
  out[0] = static_cast<double>(diag_tick_);
}
void RbfNdo::RestoreLawState(const double* in) {
  in = Take(Take(Take(Take(in, &W_M_), &W_C_), &W_G_), &W_F_);
  diag_tick_ = static_cast<long>(in[0]);
}

std::vector<ParamInfo> ControllerBase::Params() {
  using G = ParamGroup;
  return {
      Real("lambda", &g_.lambda, 0.1, 500, G::kSurface, "1/s",
           "sliding surface slope Lambda (1/s), Eq. 14"),
      Real("kv", &g_.kv, 0, 2000, G::kSurface, "N m s/rad",
           "K_v: gain on r (N m s/rad; 1/s when inertia-scaled)"),
      Real("eps_n", &g_.eps_n, 0, 20, G::kRobust, "N m",
           "eps_N: bound of the approximation error (robust term)"),
      Real("b_d", &g_.b_d, 0, 5, G::kRobust, "N m", "b_d: disturbance bound in the robust term"),
      Real("phi", &g_.phi, 0, 10, G::kRobust, "rad/s",
           "boundary layer of sat(r/phi) (rad/s); 0 = sign(r)"),
      Switch("inertia_scale", &g_.inertia_scale, G::kSurface,
             "1: K_v, robust gain, learning rates multiplied by M_nominal,ii"),
      Switch("ndo_on", &g_.ndo_on, G::kObserver, "1: subtract the disturbance observer's estimate"),
      Real("ndo_c", &g_.ndo_c, 0.1, 1000, G::kObserver, "1/s",
           "NDO gain c (L = c M^-1, p = c q_dot), Eq. 50"),
      Choice("ndo_method", &g_.ndo_method, G::kObserver, {"exact", "euler"},
             "NDO discretization: 0 exact, 1 forward Euler"),
      Real("tau_limit", &g_.tau_limit, 0, 200, G::kLimits, "N m",
           "torque clamp |tau_i| (N m); 0 = none"),
      Switch("effort_limit", &g_.effort_limit, G::kLimits,
             "1: clamp |tau_i| at the URDF's effort limit"),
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
  tau_ += h_;  // C q_dot + G
}

// ----------------------------------------------------------------------------------------------
SlidingMode::SlidingMode(const std::string& name, const ArmModel& m, const std::string& gs,
                         bool ndo)
    : ControllerBase(name, m, gs) {
  g_.ndo_on = ndo ? 1 : 0;
  if (!ndo) g_.phi = 0;  // SMC(sign)
}

void SlidingMode::Law(const Measured&, const JointReference&, double) {
  tau_ = diag_.f_true_nominal;  // nominal equivalent control: M xi1 + C xi2 + G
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
  using G = ParamGroup;
  p.push_back(Real("fz_gamma", &gamma_, 0, 1e5, G::kNetworks, "", "fuzzy adaptation rate gamma"));
  p.push_back(
      Real("fz_k", &k_emod_, 0, 10, G::kNetworks, "", "e-modification of the fuzzy weights"));
  p.push_back(Real("fz_q_range", &q_range_, 0.01, 10, G::kNetworks, "rad",
                   "membership spacing on q_i (rad)"));
  p.push_back(Real("fz_qd_range", &qd_range_, 0.01, 10, G::kNetworks, "rad/s",
                   "membership spacing on q_dot_i (rad/s)"));
  return p;
}

// ----------------------------------------------------------------------------------------------
RbfNdo::RbfNdo(const ArmModel& m, const std::string& gs) : ControllerBase("rbf_ndo", m, gs) {
  if (!IsPaper(gs)) {
    // The project's network design (control/README.md): inputs scaled to the visited range,
    // centres along the reference, widths matched to their spacing, learning rates per network.
    scaling_ = 1;
    centres_ = 1;
    width_spacing_ = 2;
    width_ = 1;
    F_M_ = 20;   // regressor xi_1 (with Lambda e_dot); diverges from ~50 on the Eigen plant
    F_C_ = 200;  // regressor xi_2 ~ q_dot_d (<= 0.75 rad/s)
    // Regressor 1; the largest term (gravity, several N m), and the one that changes fastest
    // where the arm stretches out at the end of the spiral (d f_nominal,2 / dt ~ 2.9 N m/s):
    // with 3000 the G network lagged there and the window error of f_hat rose again at 8 s
    // (0.574 / 0.109 / 0.077 / 0.138 N m at 1 / 2 / 4 / 8 s); 20000 gives 0.471 / 0.211 /
    // 0.181 / 0.125 and 7.6e-6 m RMS x; 60000 is worse (1.04 / 0.91 / 1.03 / 0.23), 120000
    // diverges (control/README.md).
    F_G_ = 20000;
    F_F_ = 300;  // regressor 1; the friction the observer leaves
    k_C_ = k_G_ = k_F_ = 0.001;
    // The e-modification's |r| is the inertia-weighted r that drives the gradient (Law). With
    // it, k_M 1 let ||W_M|| run away in the 5th carried pass (2.9, 2.7e-3 m RMS x); k_M 2 to 5
    // kept all 10 passes within Table 4 and k_M 3 settles ||W_M|| at 0.030
    // (`armlab run --scenario paper_spiral.json --passes 10`: RMS x 2.0e-5 m on pass 1,
    // 5e-6 .. 8e-6 on passes 3-10). (With the unweighted |r| of before, k_M 0.001 diverged in
    // the 3rd pass and k_M 0.01 settled ||W_M|| at 0.109.)
    k_M_ = 3;
    prior_ = 0;
    if (m.dof() > 6) {
      // The model-free design above was tuned on the paper's 6-DOF arm; on the real 7-joint
      // arm the project's variant (prior 1, the nominal model in f_hat) is the measured default.
      prior_ = 1;
      // The real 7-joint arm (assets/r7f_right_arm.urdf): its 10 N m effort limits saturate
      // under the paper's disturbances, and the weights wind up on the saturated error (F 5,
      // k 0.01 drift to 0.2 m RMS on real_arm_spiral). Slower learning and a strong
      // e-modification keep them bounded: F 3, k 5, and the M network (regressor xi_1, which
      // the saturated error drives hardest) ten times slower still: F_M 3 let ||W_M|| reach 7
      // within 1 s and the tip error 18 mm RMS; F_M 0.3 measured 0.006 / 0.008 / 0.011 mm RMS
      // (x / y / z) on real_arm_spiral (`armlab run --scenario
      // assets/scenarios/real_arm_spiral.json`), F_M 0 (frozen) 0.007 / 0.007 / 0.011.
      F_M_ = 0.3;
      F_C_ = F_G_ = F_F_ = 3;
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
  cw_.setZero(n);
  ResetLaw();
}

void RbfNdo::SetOperatingRegion(const Eigen::MatrixXd& q, const Eigen::MatrixXd& qd) {
  if (q.rows() != n_ || qd.rows() != n_ || q.cols() != qd.cols()) {
    throw std::invalid_argument("SetOperatingRegion: q and qd must be dof x N");
  }
  region_q_ = q;
  region_qd_ = qd;
  layout_.resize(0);  // rebuild the layers at the next Reset
}

void RbfNdo::ConfigureLayers() {
  const int n = n_;
  const int k = std::max(1, static_cast<int>(std::lround(nodes_)));
  const long N = region_q_.cols();
  const bool region = N > 0;
  // Per input: u = (x - offset) * gain, [-1, 1] over the visited range when scaling = 1.
  Eigen::VectorXd off = Eigen::VectorXd::Zero(2 * n),
                  gain = Eigen::VectorXd::Constant(2 * n, in_scale_);
  if (scaling_ != 0 && region) {
    constexpr double kMinHalfRange = 0.05;  // rad or rad/s: a joint that barely moves
    for (int i = 0; i < 2 * n; ++i) {
      const auto row = i < n ? region_q_.row(i) : region_qd_.row(i - n);
      const double lo = row.minCoeff(), hi = row.maxCoeff();
      off[i] = 0.5 * (lo + hi);
      gain[i] = in_scale_ / std::max(0.5 * (hi - lo), kMinHalfRange);
    }
  }
  auto centres_for = [&](int first, int count) {
    if (centres_ == 0 || !region) return RbfLayer::DiagonalCentres(count, k, c_min_, c_max_);
    Eigen::MatrixXd c(count, k);  // k samples of the reference, evenly spaced in time
    for (int j = 0; j < k; ++j) {
      const long s = k > 1 ? std::lround(static_cast<double>(j) * (N - 1) / (k - 1)) : N / 2;
      for (int i = 0; i < count; ++i) {
        const int d = first + i;
        const double x = d < n ? region_q_(d, s) : region_qd_(d - n, s);
        c(i, j) = (x - off[d]) * gain[d];
      }
    }
    return c;
  };
  auto configure = [&](RbfLayer* layer, int first, int count) {
    const Eigen::MatrixXd c = centres_for(first, count);
    const double spacing = RbfLayer::MeanSpacing(c);
    const double b = width_spacing_ > 0 && spacing > 0 ? width_spacing_ * spacing : width_;
    layer->Configure(off.segment(first, count), gain.segment(first, count), c, std::max(b, 1e-6));
  };
  configure(&lm_, 0, n);      // M(q)
  configure(&lc_, 0, 2 * n);  // C(q, q_dot)
  configure(&lg_, 0, n);      // G(q)
  configure(&lf_, n, n);      // F(q_dot)
  same_mg_ = lm_.SameLayout(lg_);
}

void RbfNdo::FitToNominal() {
  // Least squares over the region's samples: Phi W = target, ridge 1e-9 tr(Phi^T Phi) / k.
  const int n = n_;
  const long N = region_q_.cols();
  if (N == 0 || prior_ != 0) return;  // with the prior the residual target is 0: zero weights
  const int k = lm_.nodes();
  Eigen::MatrixXd Pm(N, k), Pc(N, k), Pg(N, k), Tm(N, n * n), Tc(N, n * n), Tg(N, n);
  Eigen::VectorXd qqd(2 * n);
  for (long s = 0; s < N; ++s) {
    const Eigen::VectorXd q = region_q_.col(s), qd = region_qd_.col(s);
    qqd << q, qd;
    Pm.row(s) = lm_.Evaluate(q).transpose();
    Pc.row(s) = lc_.Evaluate(qqd).transpose();
    Pg.row(s) = lg_.Evaluate(q).transpose();
    const Eigen::MatrixXd M = MassMatrix(model_, data_, q);
    const Eigen::MatrixXd C = CoriolisMatrix(model_, data_, q, qd);
    Tm.row(s) = Eigen::Map<const Eigen::RowVectorXd>(M.data(), n * n);
    Tc.row(s) = Eigen::Map<const Eigen::RowVectorXd>(C.data(), n * n);
    Tg.row(s) = GravityTorques(model_, data_, q).transpose();
  }
  auto solve = [k](const Eigen::MatrixXd& P, const Eigen::MatrixXd& T) {
    Eigen::MatrixXd A = P.transpose() * P;
    A.diagonal().array() += 1e-9 * A.trace() / k + 1e-300;
    return Eigen::MatrixXd(A.ldlt().solve(P.transpose() * T).transpose());  // outputs x k
  };
  W_M_ = solve(Pm, Tm);
  W_C_ = solve(Pc, Tc);
  W_G_ = solve(Pg, Tg);
  W_F_.setZero();
}

void RbfNdo::ResetLaw() {
  diag_tick_ = 0;
  const int n = n_;
  const int k = std::max(1, static_cast<int>(std::lround(nodes_)));
  Eigen::VectorXd layout(12);
  layout << k, c_min_, c_max_, width_, in_scale_, width_spacing_, scaling_, centres_, prior_, init_,
      static_cast<double>(region_q_.cols()), region_q_.cols() ? region_q_.sum() : 0.0;
  const bool same = layout_.size() == layout.size() && layout_ == layout;
  if (carry_ != 0 && same && W_M_.cols() == k) return;  // a second pass keeps what it learned
  if (!same) ConfigureLayers();
  layout_ = layout;
  W_M_.setZero(n * n, k);
  W_C_.setZero(n * n, k);
  W_G_.setZero(n, k);
  W_F_.setZero(n, k);
  if (init_ != 0) FitToNominal();
}

void RbfNdo::NetworkTerm(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                         const Eigen::VectorXd& xi1, const Eigen::VectorXd& xi2,
                         Eigen::VectorXd* f_out) {
  const int n = n_;
  qqd_.head(n) = q;
  qqd_.tail(n) = qd;
  const Eigen::VectorXd& pM = lm_.Evaluate(q);
  const Eigen::VectorXd& pC = lc_.Evaluate(qqd_);
  // M(q) and G(q) share their layout unless configured apart: one evaluation then serves both.
  const Eigen::VectorXd& pG = same_mg_ ? pM : lg_.Evaluate(q);
  const Eigen::VectorXd& pF = lf_.Evaluate(qd);
  Eigen::Map<Eigen::VectorXd>(Mhat_.data(), n * n).noalias() = W_M_ * pM;  // Eq. 34
  Eigen::Map<Eigen::VectorXd>(Chat_.data(), n * n).noalias() = W_C_ * pC;
  Ghat_.noalias() = W_G_ * pG;
  Fhat_.noalias() = W_F_ * pF;
  Eigen::VectorXd& f = *f_out;
  f.noalias() = Mhat_ * xi1;  // Eq. 35
  f.noalias() += Chat_ * xi2;
  f += Ghat_ + Fhat_;
}

bool RbfNdo::LearntModelTerm(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                             const Eigen::VectorXd& xi1, const Eigen::VectorXd& xi2,
                             Eigen::VectorXd* f) {
  if (q.size() != n_ || qd.size() != n_ || xi1.size() != n_ || xi2.size() != n_ ||
      f->size() != n_) {
    return false;
  }
  NetworkTerm(q, qd, xi1, xi2, f);
  if (prior_ != 0) {
    ComputeKinematicTerms(model_, data_, q, false);
    *f += MCGProduct(model_, data_, qd, xi2, xi1);
  }
  return true;
}

void RbfNdo::Law(const Measured& x, const JointReference&, double dt) {
  NetworkTerm(x.q, x.qd, xi1_, xi2_, &f_hat_);
  const Eigen::VectorXd& pM = lm_.phi();
  const Eigen::VectorXd& pC = lc_.phi();
  const Eigen::VectorXd& pG = same_mg_ ? lm_.phi() : lg_.phi();
  const Eigen::VectorXd& pF = lf_.phi();
  if (prior_ != 0) {
    f_hat_ += diag_.f_true_nominal;
    diag_.err_M = Mhat_.norm();  // the networks hold the residual
    diag_.err_C = Chat_.norm();
    diag_.err_G = Ghat_.norm();
  } else if (diag_tick_++ % kDiagStride == 0) {
    // Diagnostics only (the law does not use C): the nominal C matrix costs as much as the
    // networks, so these are sampled every kDiagStride ticks and held between.
    diag_.err_M = (Mhat_ - M_).norm();
    diag_.err_C = (Chat_ - CoriolisMatrix(model_, data_, x.q, x.qd)).norm();
    diag_.err_G = (Ghat_ - G_).norm();
  }
  tau_ = f_hat_ + kr_ + robust_;  // Eq. 24
  diag_.f_hat = f_hat_;
  if (learn_ != 0) {
    // Eq. 36 with e-modification; the gradient term explicit, the decay implicit.
    rs_ = s_.cwiseProduct(r_);
    // Columns of M_hat and C_hat weighted by s_j / max s: entry ij learns at a rate scaled to
    // its size (the wrist's xi_j, large and noisy with Lambda e_dot, moves its 1e-4 kg m^2
    // entries, not the shoulder's row).
    cw_ = s_ / std::max(s_.maxCoeff(), 1e-300);
    // The decay's |r| weighted as the gradient's s . r is (by s_j / max s): unweighted, the
    // wrist's friction limit cycle at its slow velocity reversals (r_6 ~ 1 rad/s, 300x the
    // shoulder's, a joint whose s_6 the gradient all but ignores) set the leakage of every
    // network, and the networks forgot what they had learned (window error 0.07 -> 0.31 N m
    // over 5-8 s on paper_spiral; control/README.md).
    const double nr = cw_.cwiseProduct(r_).norm();
    tmp_ = cw_.cwiseProduct(xi1_);
    R_.noalias() = rs_ * tmp_.transpose();
    diag_.w_norm_M = Learn(W_M_, pM, R_.data(), dt * F_M_, 1.0 / (1.0 + dt * k_M_ * F_M_ * nr));
    tmp_ = cw_.cwiseProduct(xi2_);
    R_.noalias() = rs_ * tmp_.transpose();
    diag_.w_norm_C = Learn(W_C_, pC, R_.data(), dt * F_C_, 1.0 / (1.0 + dt * k_C_ * F_C_ * nr));
    diag_.w_norm_G = Learn(W_G_, pG, rs_.data(), dt * F_G_, 1.0 / (1.0 + dt * k_G_ * F_G_ * nr));
    diag_.w_norm_F = Learn(W_F_, pF, rs_.data(), dt * F_F_, 1.0 / (1.0 + dt * k_F_ * F_F_ * nr));
  } else {
    diag_.w_norm_M = W_M_.norm();
    diag_.w_norm_C = W_C_.norm();
    diag_.w_norm_G = W_G_.norm();
    diag_.w_norm_F = W_F_.norm();
  }
}

std::vector<ParamInfo> RbfNdo::Params() {
  using G = ParamGroup;
  constexpr bool kReset = true;  // takes effect at the next Reset()
  auto p = ControllerBase::Params();
  p.push_back(Count("nodes", &nodes_, 1, 50, G::kNetworks, "hidden nodes per network", kReset));
  p.push_back(Real("c_min", &c_min_, -10, 0, G::kNetworks, "",
                   "first node centre (centres = 0, scaled units)", kReset));
  p.push_back(Real("c_max", &c_max_, 0, 10, G::kNetworks, "",
                   "last node centre (centres = 0, scaled units)", kReset));
  p.push_back(Real("width", &width_, 0.01, 100, G::kNetworks, "",
                   "Gaussian width b, Eq. 17 (when width_spacing = 0)", kReset));
  p.push_back(Real("width_spacing", &width_spacing_, 0, 10, G::kNetworks, "",
                   "b = this times the mean spacing of neighbouring centres; 0: b = width",
                   kReset));
  p.push_back(Real("in_scale", &in_scale_, 0.01, 100, G::kNetworks, "",
                   "network input scaling (times the range's)", kReset));
  p.push_back(Switch("scaling", &scaling_, G::kNetworks,
                     "1: each input scaled to [-1, 1] over the range the task visits; 0: raw",
                     kReset));
  p.push_back(Choice("centres", &centres_, G::kNetworks, {"diagonal", "reference"},
                     "0: c_j 1 on linspace(c_min, c_max) (the paper's); 1: along the reference",
                     kReset));
  p.push_back(
      Real("F_M", &F_M_, 0, 1e5, G::kNetworks, "", "learning rate of the M network, Eq. 36"));
  p.push_back(Real("F_C", &F_C_, 0, 1e5, G::kNetworks, "", "learning rate of the C network"));
  p.push_back(Real("F_G", &F_G_, 0, 1e5, G::kNetworks, "", "learning rate of the G network"));
  p.push_back(Real("F_F", &F_F_, 0, 1e5, G::kNetworks, "", "learning rate of the F network"));
  p.push_back(Real("k_M", &k_M_, 0, 10, G::kNetworks, "", "e-modification k_M"));
  p.push_back(Real("k_C", &k_C_, 0, 10, G::kNetworks, "", "e-modification k_C"));
  p.push_back(Real("k_G", &k_G_, 0, 10, G::kNetworks, "", "e-modification k_G"));
  p.push_back(Real("k_F", &k_F_, 0, 10, G::kNetworks, "", "e-modification k_F"));
  p.push_back(Switch("prior", &prior_, G::kNetworks,
                     "0: model-free f_hat (the paper's); 1: nominal model + networks (project "
                     "variant)",
                     kReset));
  p.push_back(Choice("init", &init_, G::kNetworks, {"zero", "fit"},
                     "initial weights: 0 zero (cold), 1 least-squares fit to the nominal model",
                     kReset));
  p.push_back(Switch("learn", &learn_, G::kNetworks,
                     "0: weights frozen at their initial values (Eq. 36 off)"));
  p.push_back(
      Switch("carry", &carry_, G::kNetworks, "1: Reset keeps the learned weights (a second pass)"));
  return p;
}

// ----------------------------------------------------------------------------------------------
std::vector<std::string> ControllerNames() {
  return {"rbf_ndo", "smc_ndo", "smc_sign", "pd_ndo", "fa_smc", "ctc"};
}

bool UsesExactModel(const std::string& name) { return name == "ctc"; }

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
