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
  void Reset(double dt, double window_s, size_t expected_ticks, int stride = 10);
  void Add(double t, const Eigen::VectorXd& f_hat, const Eigen::VectorXd& f,
           const control::Diagnostics& d);
  const Learning& result() const { return out_; }

 private:
  Learning out_;
  double dt_ = 1e-3;
  long ticks_ = 0, in_window_ = 0, per_window_ = 1000;
  int stride_ = 10;
  double s_f_ = 0, s_fn_ = 0, s_m_ = 0, s_c_ = 0, s_g_ = 0;
};

}  // namespace armlab::sim
