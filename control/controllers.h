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
#pragma once

#include <Eigen/Dense>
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

}  // namespace armlab::control
