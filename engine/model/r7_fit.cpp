#include "engine/model/r7_fit.h"

#include <Eigen/Cholesky>
#include <cmath>
#include <random>

#include "engine/model/dynamics.h"

namespace armlab {
namespace {

constexpr double kRotWeight = 0.1;  // m per rad in the residual

Eigen::Isometry3d FromParams(const double* x) {
  const Eigen::Vector3d w(x[0], x[1], x[2]);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double a = w.norm();
  if (a > 1e-15) T.linear() = Eigen::AngleAxisd(a, w / a).toRotationMatrix();
  T.translation() << x[3], x[4], x[5];
  return T;
}

struct Problem {
  const ArmModel& dh;
  const ArmModel& real;
  std::vector<Eigen::VectorXd> qs;
  std::array<double, 6> sign;
  mutable ArmData ddh, dreal;

  Problem(const ArmModel& d, const ArmModel& r) : dh(d), real(r), ddh(d), dreal(r) {}

  R7Mapping Mapping(const Eigen::VectorXd& x) const {
    R7Mapping m;
    m.sign = sign;
    // Offsets of joints 1 and 6 are fixed to 0: a base rotation about z0 is exactly the same
    // as an offset of joint 1 (and a tool rotation about z6 as one of joint 6), so the fit
    // adopts the convention that the paper's theta_1 = 0 and theta_6 = 0 are the real
    // robot's zero of r_shoulder_p and r_wrist_p.
    for (int j = 1; j < 5; ++j) m.offset[static_cast<size_t>(j)] = x[12 + j];
    m.base = FromParams(x.data());
    m.tool = FromParams(x.data() + 6);
    return m;
  }

  Eigen::VectorXd Residual(const Eigen::VectorXd& x) const {
    const R7Mapping m = Mapping(x);
    Eigen::VectorXd r(static_cast<Eigen::Index>(qs.size() * 6));
    for (size_t s = 0; s < qs.size(); ++s) {
      const Eigen::Matrix<double, 6, 1> qdh = qs[s];
      const Eigen::VectorXd qr = m.ToReal(qdh);
      const Eigen::Isometry3d pred = m.base * TipPose(dh, ddh, qs[s]) * m.tool;
      const Eigen::Isometry3d& meas = TipPose(real, dreal, qr);
      Vector6d e = PoseError(meas, pred);
      e.tail<3>() *= kRotWeight;
      r.segment<6>(static_cast<Eigen::Index>(6 * s)) = e;
    }
    return r;
  }

  double Solve(Eigen::VectorXd& x, int iterations) const {
    double lambda = 1e-3;
    Eigen::VectorXd r = Residual(x);
    double cost = r.squaredNorm();
    Eigen::MatrixXd J(r.size(), x.size());
    for (int it = 0; it < iterations; ++it) {
      for (int k = 0; k < x.size(); ++k) {
        Eigen::VectorXd xp = x;
        const double h = 1e-7;
        xp[k] += h;
        J.col(k) = (Residual(xp) - r) / h;
      }
      const Eigen::MatrixXd H = J.transpose() * J;
      const Eigen::VectorXd g = J.transpose() * r;
      bool improved = false;
      for (int tries = 0; tries < 10 && !improved; ++tries) {
        Eigen::MatrixXd A = H;
        A.diagonal() += lambda * (H.diagonal().array() + 1e-9).matrix();
        const Eigen::VectorXd dx = -A.ldlt().solve(g);
        const Eigen::VectorXd xn = x + dx;
        const Eigen::VectorXd rn = Residual(xn);
        if (rn.squaredNorm() < cost) {
          x = xn;
          r = rn;
          improved = cost - rn.squaredNorm() > 1e-18;
          cost = rn.squaredNorm();
          lambda = std::max(lambda * 0.3, 1e-12);
          if (!improved) return cost;
          improved = true;
        } else {
          lambda *= 10.0;
        }
      }
      if (!improved) break;
    }
    return cost;
  }
};

}  // namespace

void R7MappingResidual(const R7Mapping& m, const ArmModel& dh, const ArmModel& real, int samples,
                       unsigned seed, double* rms_m, double* rms_rad) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  ArmData ddh(dh), dreal(real);
  double sp = 0.0, sr = 0.0;
  for (int s = 0; s < samples; ++s) {
    Eigen::Matrix<double, 6, 1> q;
    for (int j = 0; j < 6; ++j) q[j] = u(rng);
    const Eigen::VectorXd qdh = q;
    const Eigen::VectorXd qr = m.ToReal(q);
    const Eigen::Isometry3d pred = m.base * TipPose(dh, ddh, qdh) * m.tool;
    const Vector6d e = PoseError(TipPose(real, dreal, qr), pred);
    sp += e.head<3>().squaredNorm();
    sr += e.tail<3>().squaredNorm();
  }
  *rms_m = std::sqrt(sp / samples);
  *rms_rad = std::sqrt(sr / samples);
}

R7Mapping FitR7Mapping(const ArmModel& dh, const ArmModel& real, int restarts, unsigned seed) {
  if (dh.dof() != 6 || real.dof() != 6) {
    throw ModelError("FitR7Mapping: both chains must have 6 joints");
  }
  Problem p(dh, real);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int s = 0; s < 30; ++s) {
    Eigen::VectorXd q(6);
    for (int j = 0; j < 6; ++j) q[j] = u(rng);
    p.qs.push_back(q);
  }
  double best = std::numeric_limits<double>::infinity();
  R7Mapping best_map;
  for (int pattern = 0; pattern < 64; ++pattern) {
    for (int j = 0; j < 6; ++j) p.sign[static_cast<size_t>(j)] = (pattern >> j) & 1 ? -1.0 : 1.0;
    for (int r = 0; r < restarts; ++r) {
      Eigen::VectorXd x(18);
      for (int k = 0; k < 18; ++k) x[k] = (k % 6 < 3 || k >= 12) ? 3.0 * u(rng) : 0.2 * u(rng);
      double cost = p.Solve(x, 15);
      if (cost > 10.0 * best + 1e-6) continue;
      cost = p.Solve(x, 200);
      if (cost < best) {
        best = cost;
        best_map = p.Mapping(x);
      }
    }
  }
  for (double& o : best_map.offset) o = std::remainder(o, 2.0 * M_PI);
  R7MappingResidual(best_map, dh, real, 200, seed + 1, &best_map.residual_m,
                    &best_map.residual_rad);
  return best_map;
}

}  // namespace armlab
