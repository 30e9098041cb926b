#include "app/lab/learning.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <utility>

namespace armlab::sim {

const LearningWindow* Learning::At(double time) const {
  for (const auto& w : windows) {
    if (std::abs(w.t_end - time) < 1e-6 + 1e-3 * window_s) return &w;
  }
  return nullptr;
}

std::string LearningJsonText(const Learning& l) {
  nlohmann::ordered_json j;
  j["window_s"] = l.window_s;
  std::vector<double> t, f, fn, m, c, g, wm, wc, wg, wf, pn, pt;
  bool path = false;
  for (const auto& w : l.windows) {
    t.push_back(w.t_end);
    f.push_back(w.f_err);
    fn.push_back(w.f_err_nominal);
    m.push_back(w.m_err);
    c.push_back(w.c_err);
    g.push_back(w.g_err);
    wm.push_back(w.w_M);
    wc.push_back(w.w_C);
    wg.push_back(w.w_G);
    wf.push_back(w.w_F);
    pn.push_back(w.path_err_nominal);
    pt.push_back(w.path_err);
    path = path || w.path_err_nominal >= 0;
  }
  j["t_end_s"] = t;
  j["f_hat_error_Nm"] = f;
  j["f_hat_error_nominal_Nm"] = fn;
  j["M_error"] = m;
  j["C_error"] = c;
  j["G_error_Nm"] = g;
  j["w_norm_M"] = wm;
  j["w_norm_C"] = wc;
  j["w_norm_G"] = wg;
  j["w_norm_F"] = wf;
  if (path) {
    j["path_f_hat_error_nominal_Nm"] = pn;
    j["path_f_hat_error_Nm"] = pt;
  }
  nlohmann::ordered_json at = nlohmann::ordered_json::object();
  for (double s : {1.0, 2.0, 4.0, 8.0}) {
    const LearningWindow* w = l.At(s);
    if (!w) continue;
    char key[16];
    std::snprintf(key, sizeof key, "%g", s);
    at[key] = {{"f_hat_error_Nm", w->f_err}, {"f_hat_error_nominal_Nm", w->f_err_nominal},
               {"M_error", w->m_err},        {"C_error", w->c_err},
               {"G_error_Nm", w->g_err},     {"w_norm_M", w->w_M},
               {"w_norm_C", w->w_C},         {"w_norm_G", w->w_G},
               {"w_norm_F", w->w_F}};
    if (w->path_err_nominal >= 0) {
      at[key]["path_f_hat_error_nominal_Nm"] = w->path_err_nominal;
      at[key]["path_f_hat_error_Nm"] = w->path_err;
    }
  }
  j["at_s"] = at;
  j["units"] = {
      {"f_hat_error_Nm",
       "RMS over the window ending at t of ||f_hat - f||, f = M xi1 + C xi2 + G + F of the true "
       "model with the plant's friction (the observer takes the friction and the model error)"},
      {"f_hat_error_nominal_Nm",
       "RMS over the window of ||f_hat - f_nominal|| (M_n xi1 + C_n xi2 + G_n of the controller's "
       "nominal model: with the observer on that model, this is what the networks must learn)"},
      {"M_error", "RMS over the window of ||M_hat - M_n||_F (kg m^2)"},
      {"C_error", "RMS over the window of ||C_hat - C_n||_F (kg m^2/s)"},
      {"G_error_Nm", "RMS over the window of ||G_hat - G_n||"},
      {"w_norm", "Frobenius norm of the weights at the window's end"},
      {"path_f_hat_error_nominal_Nm",
       "the networks as they are at t, evaluated along the whole reference path (its samples, "
       "e = 0): RMS of ||f_hat - f_nominal||. Does not depend on where the arm is at t"},
      {"path_f_hat_error_Nm",
       "the same against the true f with the friction Fc sign(qd_d) + Fv qd_d: with the observer "
       "on, the observer carries the model error f - f_nominal, so this stays near it"}};
  return j.dump();
}

void LearningTracker::Reset(double dt, double window_s, size_t expected_ticks, int stride,
                            LearningPath path) {
  path_ = std::move(path);
  f_probe_.setZero(path_.q.empty() ? 0 : path_.q.front().size());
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

void LearningTracker::Save(Checkpoint* c) const {
  c->ticks = ticks_;
  c->in_window = in_window_;
  c->s_f = s_f_;
  c->s_fn = s_fn_;
  c->s_m = s_m_;
  c->s_c = s_c_;
  c->s_g = s_g_;
  c->windows = out_.windows.size();
  c->series = out_.t.size();
}

bool LearningTracker::Fits(const Checkpoint& c, const Learning* full) const {
  const Learning& src = full ? *full : out_;
  for (const std::vector<double>* v :
       {&src.t, &src.f_err, &src.f_err_nominal, &src.m_err, &src.c_err, &src.g_err, &src.w_M,
        &src.w_C, &src.w_G, &src.w_F}) {
    if (full ? v->size() != c.series : v->size() < c.series) return false;
  }
  return (full ? src.windows.size() == c.windows : src.windows.size() >= c.windows) &&
         c.ticks >= 0 && c.in_window >= 0 && c.in_window < per_window_;
}

bool LearningTracker::Restore(const Checkpoint& c, const Learning* full) {
  if (!Fits(c, full)) return false;
  const Learning& src = full ? *full : out_;
  auto series = {&src.t,     &src.f_err, &src.f_err_nominal, &src.m_err, &src.c_err,
                 &src.g_err, &src.w_M,   &src.w_C,           &src.w_G,   &src.w_F};
  std::vector<double>* mine[] = {&out_.t,     &out_.f_err, &out_.f_err_nominal, &out_.m_err,
                                 &out_.c_err, &out_.g_err, &out_.w_M,           &out_.w_C,
                                 &out_.w_G,   &out_.w_F};
  size_t i = 0;
  for (const std::vector<double>* v : series) {
    // assign keeps the capacity Reset() reserved (no allocation while it suffices).
    if (full) mine[i]->assign(v->begin(), v->end());
    mine[i++]->resize(c.series);
  }
  if (full) out_.windows.assign(full->windows.begin(), full->windows.end());
  out_.windows.resize(c.windows);
  ticks_ = c.ticks;
  in_window_ = c.in_window;
  s_f_ = c.s_f;
  s_fn_ = c.s_fn;
  s_m_ = c.s_m;
  s_c_ = c.s_c;
  s_g_ = c.s_g;
  return true;
}

void LearningTracker::Add(double t, const Eigen::VectorXd& f_hat, const Eigen::VectorXd& f,
                          const control::Diagnostics& d, control::Controller* controller) {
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
    PathErrors(controller, &w);
    out_.windows.push_back(w);
    in_window_ = 0;
    s_f_ = s_fn_ = s_m_ = s_c_ = s_g_ = 0;
  }
}

void LearningTracker::PathErrors(control::Controller* controller, LearningWindow* w) {
  if (!controller || path_.q.empty()) return;
  double s_n = 0, s_t = 0;
  for (size_t i = 0; i < path_.q.size(); ++i) {
    if (!controller->LearntModelTerm(path_.q[i], path_.qd[i], path_.xi1[i], path_.xi2[i],
                                     &f_probe_)) {
      return;
    }
    s_n += (f_probe_ - path_.f_nominal[i]).squaredNorm();
    s_t += (f_probe_ - path_.f[i]).squaredNorm();
  }
  const double k = 1.0 / static_cast<double>(path_.q.size());
  w->path_err_nominal = std::sqrt(s_n * k);
  w->path_err = std::sqrt(s_t * k);
}

}  // namespace armlab::sim
