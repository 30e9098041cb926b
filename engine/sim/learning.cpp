#include "engine/sim/learning.h"

#include <cmath>

namespace armlab::sim {

const LearningWindow* Learning::At(double time) const {
  for (const auto& w : windows) {
    if (std::abs(w.t_end - time) < 1e-6 + 1e-3 * window_s) return &w;
  }
  return nullptr;
}

void LearningTracker::Reset(double dt, double window_s, size_t expected_ticks, int stride) {
  dt_ = dt;
  stride_ = stride;
  out_ = Learning{};
  out_.window_s = window_s;
  per_window_ = std::max(1L, std::lround(window_s / dt));
  ticks_ = in_window_ = 0;
  s_f_ = s_fn_ = s_m_ = s_c_ = s_g_ = 0;
  const size_t n = expected_ticks / static_cast<size_t>(stride) + 2;
  for (auto* v : {&out_.t, &out_.f_err, &out_.f_err_nominal, &out_.m_err, &out_.c_err, &out_.g_err,
                  &out_.w_M, &out_.w_C, &out_.w_G, &out_.w_F}) {
    v->reserve(n);
  }
  out_.windows.reserve(static_cast<size_t>(expected_ticks / per_window_) + 2);
}

void LearningTracker::Add(double t, const Eigen::VectorXd& f_hat, const Eigen::VectorXd& f,
                          const control::Diagnostics& d) {
  const double ef = f_hat.size() == f.size() ? (f_hat - f).norm() : 0.0;
  const double en =
      f_hat.size() == d.f_true_nominal.size() ? (f_hat - d.f_true_nominal).norm() : 0.0;
  s_f_ += ef * ef;
  s_fn_ += en * en;
  s_m_ += d.err_M * d.err_M;
  s_c_ += d.err_C * d.err_C;
  s_g_ += d.err_G * d.err_G;
  if (ticks_ % stride_ == 0) {
    out_.t.push_back(t);
    out_.f_err.push_back(ef);
    out_.f_err_nominal.push_back(en);
    out_.m_err.push_back(d.err_M);
    out_.c_err.push_back(d.err_C);
    out_.g_err.push_back(d.err_G);
    out_.w_M.push_back(d.w_norm_M);
    out_.w_C.push_back(d.w_norm_C);
    out_.w_G.push_back(d.w_norm_G);
    out_.w_F.push_back(d.w_norm_F);
  }
  ++ticks_;
  if (++in_window_ == per_window_) {
    const double k = 1.0 / static_cast<double>(in_window_);
    LearningWindow w;
    w.t_end = static_cast<double>(ticks_) * dt_;
    w.f_err = std::sqrt(s_f_ * k);
    w.f_err_nominal = std::sqrt(s_fn_ * k);
    w.m_err = std::sqrt(s_m_ * k);
    w.c_err = std::sqrt(s_c_ * k);
    w.g_err = std::sqrt(s_g_ * k);
    w.w_M = d.w_norm_M;
    w.w_C = d.w_norm_C;
    w.w_G = d.w_norm_G;
    w.w_F = d.w_norm_F;
    out_.windows.push_back(w);
    in_window_ = 0;
    s_f_ = s_fn_ = s_m_ = s_c_ = s_g_ = 0;
  }
}

}  // namespace armlab::sim
