// What the networks learn, over time: per window of `window_s` the RMS of the approximation
// errors of f_hat (against the true f of the record and against the nominal model's f) and of
// the networks' M, C, G against the nominal model's, and the weight norms at the window's end.
// Filled once per tick from the tick record and the controller's diagnostics.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "control/controller.h"

namespace armlab::sim {

struct LearningWindow {
  double t_end = 0;          // s
  double f_err = 0;          // RMS ||f_hat - f|| (N m), f: the true model with the friction
  double f_err_nominal = 0;  // RMS ||f_hat - f_nominal|| (N m), what the networks converge to
  double m_err = 0, c_err = 0,
         g_err = 0;  // RMS ||M_hat - M_n||_F, ||C_hat - C_n||_F, ||G_hat - G_n||
  double w_M = 0, w_C = 0, w_G = 0, w_F = 0;  // weight norms at t_end
  // The networks as they are at t_end, evaluated along the whole path (LearningPath): RMS over
  // its samples of ||f_hat - f_nominal|| and ||f_hat - f|| (-1 where not measured). Unlike the
  // window RMS above, this does not depend on which part of the path the arm is on at t_end.
  double path_err_nominal = -1, path_err = -1;
};

// The task's path sampled for LearningWindow's path errors: per sample the state and the
// regressors on the reference (e = 0: xi1 = qdd_d, xi2 = qd_d) and the two targets
// f_nominal = M_n qdd_d + C_n qd_d + G_n and f = M qdd_d + C qd_d + G + Fc sign(qd_d) + Fv qd_d.
struct LearningPath {
  std::vector<Eigen::VectorXd> q, qd, xi1, xi2, f_nominal, f;
};

struct Learning {
  double window_s = 1.0;
  std::vector<LearningWindow> windows;  // completed windows, in time order
  // Series every `stride` ticks for the plots (the same quantities, instantaneous).
  std::vector<double> t, f_err, f_err_nominal, m_err, c_err, g_err, w_M, w_C, w_G, w_F;
  // The window ending at time t (within half a tick), or nullptr.
  const LearningWindow* At(double time) const;
};

// The JSON object of metrics.json's "learning" block: per window and at 1, 2, 4, 8 s.
std::string LearningJsonText(const Learning& learning);

class LearningTracker {
 public:
  // expected_ticks sizes the buffers (no allocation per tick within it).
  // path: empty for no path errors.
  void Reset(double dt, double window_s, size_t expected_ticks, int stride = 10,
             LearningPath path = {});
  // One tick. At the end of each window the controller's learnt model (LearntModelTerm) is
  // evaluated along the path; allocation-free.
  void Add(double t, const Eigen::VectorXd& f_hat, const Eigen::VectorXd& f,
           const control::Diagnostics& d, control::Controller* controller = nullptr);
  const Learning& result() const { return out_; }

  // State checkpoints (app/lab/session_state.h): the running sums and the lengths of what
  // only grows (windows, series). Restore with `full` (a whole Learning, e.g. from a state
  // file; allocates) or nullptr to cut this tracker's own result back to the lengths (a
  // checkpoint of its own past; no allocation). False (nothing changed) when they do not fit.
  struct Checkpoint {
    long ticks = 0, in_window = 0;
    double s_f = 0, s_fn = 0, s_m = 0, s_c = 0, s_g = 0;
    size_t windows = 0, series = 0;
  };
  void Save(Checkpoint* c) const;
  bool Restore(const Checkpoint& c, const Learning* full);
  bool Fits(const Checkpoint& c, const Learning* full) const;

 private:
  void PathErrors(control::Controller* controller, LearningWindow* w);

  Learning out_;
  LearningPath path_;
  Eigen::VectorXd f_probe_;
  double dt_ = 1e-3;
  long ticks_ = 0, in_window_ = 0, per_window_ = 1000;
  int stride_ = 10;
  double s_f_ = 0, s_fn_ = 0, s_m_ = 0, s_c_ = 0, s_g_ = 0;
};

}  // namespace armlab::sim
