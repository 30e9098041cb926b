// Spatial-vector algorithms (Featherstone), every quantity in the base frame at the base
// origin, motion vectors [omega; v_O], force vectors [n_O; f].
#include "engine/model/dynamics.h"

#include <Eigen/Cholesky>
#include <cmath>

namespace armlab {
namespace {

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

// v x m for motion vectors.
inline Vector6d CrossMotion(const Vector6d& v, const Vector6d& m) {
  Vector6d out;
  out.head<3>() = v.head<3>().cross(m.head<3>());
  out.tail<3>() = v.tail<3>().cross(m.head<3>()) + v.head<3>().cross(m.tail<3>());
  return out;
}

// v x* f for force vectors.
inline Vector6d CrossForce(const Vector6d& v, const Vector6d& f) {
  Vector6d out;
  out.head<3>() = v.head<3>().cross(f.head<3>()) + v.tail<3>().cross(f.tail<3>());
  out.tail<3>() = v.head<3>().cross(f.tail<3>());
  return out;
}

// The matrix of v -> v x* h (h fixed).
inline Matrix6d CrossForceBar(const Vector6d& h) {
  Matrix6d X = Matrix6d::Zero();
  X.topLeftCorner<3, 3>() = -Skew(h.head<3>());
  X.topRightCorner<3, 3>() = -Skew(h.tail<3>());
  X.bottomLeftCorner<3, 3>() = -Skew(h.tail<3>());
  return X;
}

}  // namespace

ArmData::ArmData(const ArmModel& model) {
  const int n = model.dof();
  const size_t un = static_cast<size_t>(n);
  oMb.assign(un, Eigen::Isometry3d::Identity());
  oMf.assign(model.frames.size(), Eigen::Isometry3d::Identity());
  S = Matrix6Xd::Zero(6, n);
  com.assign(un, Eigen::Vector3d::Zero());
  Icom.assign(un, Eigen::Matrix3d::Zero());
  I.assign(un, Matrix6d::Zero());
  Ic.assign(un, Matrix6d::Zero());
  Bc.assign(un, Matrix6d::Zero());
  v.assign(un, Vector6d::Zero());
  a.assign(un, Vector6d::Zero());
  f.assign(un, Vector6d::Zero());
  J = Matrix6Xd::Zero(6, n);
  Sdot = Matrix6Xd::Zero(6, n);
  tmp6n = Matrix6Xd::Zero(6, n);
  M = Eigen::MatrixXd::Zero(n, n);
  C = Eigen::MatrixXd::Zero(n, n);
  G = Eigen::VectorXd::Zero(n);
  tau = Eigen::VectorXd::Zero(n);
}

namespace {
// Body poses and joint axes only (what the dynamics need), without the extra frames.
void BodyKinematics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q) {
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Joint& j = model.joints[static_cast<size_t>(i)];
    const Eigen::Isometry3d parent =
        i == 0 ? Eigen::Isometry3d::Identity() : data.oMb[static_cast<size_t>(i - 1)];
    Eigen::Isometry3d& T = data.oMb[static_cast<size_t>(i)];
    T = parent * j.origin;
    const Eigen::Vector3d axis_w = T.linear() * j.axis;
    if (j.type == JointType::kPrismatic) {
      T.translation() += axis_w * q[i];
      data.S.col(i) << Eigen::Vector3d::Zero(), axis_w;
    } else {
      if (j.axis == Eigen::Vector3d::UnitZ()) {  // the D-H case: R Rz(q), column-wise
        const double c = std::cos(q[i]), s = std::sin(q[i]);
        const Eigen::Vector3d x = T.linear().col(0), y = T.linear().col(1);
        T.linear().col(0) = c * x + s * y;
        T.linear().col(1) = c * y - s * x;
      } else {
        T.linear() = T.linear() * Eigen::AngleAxisd(q[i], j.axis).toRotationMatrix();
      }
      data.S.col(i) << axis_w, T.translation().cross(axis_w);
    }
  }
}
// Frame k's pose on the body poses of data (BodyKinematics).
void PlaceFrame(const ArmModel& model, ArmData& data, size_t k) {
  const Frame& fr = model.frames.at(k);
  data.oMf[k] = fr.body < 0 ? fr.placement : data.oMb[static_cast<size_t>(fr.body)] * fr.placement;
  if (static_cast<int>(k) == model.tip_frame) data.oMtip = data.oMf[k];
}
}  // namespace

void ForwardKinematics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q) {
  BodyKinematics(model, data, q);
  for (size_t k = 0; k < model.frames.size(); ++k) PlaceFrame(model, data, k);
}

void FrameForwardKinematics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                            int frame) {
  BodyKinematics(model, data, q);
  const int fi = frame < 0 ? model.tip_frame : frame;
  if (fi >= 0) PlaceFrame(model, data, static_cast<size_t>(fi));
}

const Eigen::Isometry3d& TipPose(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q) {
  ForwardKinematics(model, data, q);
  return data.oMtip;
}

void FrameJacobianFromKinematics(const ArmModel& model, const ArmData& kin, int frame,
                                 Matrix6Xd* J) {
  const int fi = frame < 0 ? model.tip_frame : frame;
  const Frame& fr = model.frames.at(static_cast<size_t>(fi));
  const Eigen::Vector3d p = kin.oMf[static_cast<size_t>(fi)].translation();
  J->setZero();
  for (int i = 0; i <= fr.body; ++i) {
    const Eigen::Vector3d w = kin.S.col(i).head<3>();
    J->col(i) << kin.S.col(i).tail<3>() + w.cross(p), w;
  }
}

namespace {
// Jacobian of a frame on the current kinematics.
const Matrix6Xd& JacobianFromKinematics(const ArmModel& model, ArmData& data, int frame) {
  FrameJacobianFromKinematics(model, data, frame, &data.J);
  return data.J;
}
}  // namespace

const Matrix6Xd& FrameJacobian(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                               int frame) {
  ForwardKinematics(model, data, q);
  return JacobianFromKinematics(model, data, frame);
}

Vector6d FrameJdotQdFromKinematics(const ArmModel& model, const ArmData& kin,
                                   const Eigen::VectorXd& qd, int frame) {
  const int fi = frame < 0 ? model.tip_frame : frame;
  const Frame& fr = model.frames.at(static_cast<size_t>(fi));
  // Spatial velocity v and bias acceleration a (qdd = 0) of the frame's body at the base
  // origin: v_i = v_{i-1} + S_i qd_i, a_i = a_{i-1} + v_i x S_i qd_i (Sdot_i = v_i x S_i).
  Vector6d v = Vector6d::Zero(), a = Vector6d::Zero();
  for (int i = 0; i <= fr.body; ++i) {
    const Vector6d vj = kin.S.col(i) * qd[i];
    v += vj;
    a += CrossMotion(v, vj);
  }
  // Classical acceleration of the body point p: a_O + alpha x p + w x (v_O + w x p).
  const Eigen::Vector3d p = kin.oMf[static_cast<size_t>(fi)].translation();
  const Eigen::Vector3d w = v.head<3>(), alpha = a.head<3>();
  const Eigen::Vector3d vp = v.tail<3>() + w.cross(p);
  Vector6d out;
  out << a.tail<3>() + alpha.cross(p) + w.cross(vp), alpha;
  return out;
}

Vector6d FrameJdotQd(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd, int frame) {
  ForwardKinematics(model, data, q);
  JacobianFromKinematics(model, data, frame);
  return FrameJdotQdFromKinematics(model, data, qd, frame);
}

namespace {
// CoMs and rotational inertias of the bodies in the base frame (needs ForwardKinematics).
void BodyInertials(const ArmModel& model, ArmData& data) {
  for (int i = 0; i < model.dof(); ++i) {
    const size_t ui = static_cast<size_t>(i);
    const Body& b = model.bodies[ui];
    const Eigen::Isometry3d& T = data.oMb[ui];
    data.com[ui] = T * b.com;
    data.Icom[ui].noalias() = T.linear() * b.inertia * T.linear().transpose();
  }
}

// Full 6x6 spatial inertias from BodyInertials (for the matrix algorithms).
void BodyInertias(const ArmModel& model, ArmData& data) {
  BodyInertials(model, data);
  for (int i = 0; i < model.dof(); ++i) {
    const size_t ui = static_cast<size_t>(i);
    const double m = model.bodies[ui].mass;
    const Eigen::Matrix3d cx = Skew(data.com[ui]);
    Matrix6d& Ii = data.I[ui];
    Ii.topLeftCorner<3, 3>() = data.Icom[ui] + m * cx * cx.transpose();
    Ii.topRightCorner<3, 3>() = m * cx;
    Ii.bottomLeftCorner<3, 3>() = m * cx.transpose();
    Ii.bottomRightCorner<3, 3>() = m * Eigen::Matrix3d::Identity();
  }
}

// I v for a body of mass m, CoM c and rotational inertia Ic about it (base frame):
// [Ic w + c x h; h] with h = m (v_O + w x c), the momentum.
inline Vector6d ApplyInertia(double m, const Eigen::Vector3d& c, const Eigen::Matrix3d& Ic,
                             const Vector6d& v) {
  const Eigen::Vector3d w = v.head<3>();
  const Eigen::Vector3d h = m * (v.tail<3>() + w.cross(c));
  Vector6d out;
  out.head<3>() = Ic * w + c.cross(h);
  out.tail<3>() = h;
  return out;
}

// RNEA on the current kinematics and inertials, with gravity scaled by g_scale (0 or 1).
void RneaPass(const ArmModel& model, ArmData& data, const Eigen::VectorXd& qd,
              const Eigen::VectorXd* qdd, double g_scale) {
  const int n = model.dof();
  Vector6d v_prev = Vector6d::Zero();
  Vector6d a_prev;
  a_prev << Eigen::Vector3d::Zero(), -g_scale * model.gravity;  // base accelerates against g
  for (int i = 0; i < n; ++i) {
    const size_t ui = static_cast<size_t>(i);
    const double m = model.bodies[ui].mass;
    const Vector6d vJ = data.S.col(i) * qd[i];
    data.v[ui] = v_prev + vJ;
    data.a[ui] = a_prev + CrossMotion(data.v[ui], vJ);
    if (qdd) data.a[ui] += data.S.col(i) * (*qdd)[i];
    const Vector6d h = ApplyInertia(m, data.com[ui], data.Icom[ui], data.v[ui]);
    data.f[ui] =
        ApplyInertia(m, data.com[ui], data.Icom[ui], data.a[ui]) + CrossForce(data.v[ui], h);
    v_prev = data.v[ui];
    a_prev = data.a[ui];
  }
  for (int i = n - 1; i >= 0; --i) {
    const size_t ui = static_cast<size_t>(i);
    data.tau[i] = data.S.col(i).dot(data.f[ui]);
    if (i > 0) data.f[ui - 1] += data.f[ui];
  }
}
}  // namespace

const Eigen::VectorXd& InverseDynamics(const ArmModel& model, ArmData& data,
                                       const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                       const Eigen::VectorXd& qdd) {
  BodyKinematics(model, data, q);
  BodyInertials(model, data);
  RneaPass(model, data, qd, &qdd, 1.0);
  return data.tau;
}

const Eigen::VectorXd& CoriolisTorques(const ArmModel& model, ArmData& data,
                                       const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  BodyKinematics(model, data, q);
  BodyInertials(model, data);
  RneaPass(model, data, qd, nullptr, 0.0);
  return data.tau;
}

const Eigen::VectorXd& GravityTorques(const ArmModel& model, ArmData& data,
                                      const Eigen::VectorXd& q) {
  BodyKinematics(model, data, q);
  BodyInertials(model, data);
  data.G.setZero();  // serves as qd = 0
  RneaPass(model, data, data.G, nullptr, 1.0);
  data.G = data.tau;
  return data.G;
}

namespace {
// M from the composite inertias data.Ic (CRBA's second half).
void MassFromComposites(const ArmModel& model, ArmData& data) {
  const int n = model.dof();
  for (int i = 0; i < n; ++i) {
    const Vector6d F = data.Ic[static_cast<size_t>(i)] * data.S.col(i);
    for (int j = 0; j <= i; ++j) {
      data.M(i, j) = data.M(j, i) = data.S.col(j).dot(F);
    }
  }
}

}  // namespace

namespace {
// CRBA on the bodies' mass, CoM and rotational inertia (BodyInertials), without 6 x 6 matrices:
// the composite of bodies i..n-1 is (m, h = m c, Ibar = sum Icom + m (|c|^2 - c c^T)), about the
// base origin, and its spatial inertia times S_i = [w; v] is [Ibar w + h x v; m v - h x w].
void MassFromInertials(const ArmModel& model, ArmData& data) {
  const int n = model.dof();
  double m = 0.0;
  Eigen::Vector3d h = Eigen::Vector3d::Zero();
  Eigen::Matrix3d Ibar = Eigen::Matrix3d::Zero();
  for (int i = n - 1; i >= 0; --i) {
    const size_t ui = static_cast<size_t>(i);
    const double mi = model.bodies[ui].mass;
    const Eigen::Vector3d& c = data.com[ui];
    m += mi;
    h += mi * c;
    Ibar += data.Icom[ui];
    Ibar.diagonal().array() += mi * c.squaredNorm();
    Ibar.noalias() -= (mi * c) * c.transpose();
    const auto w = data.S.col(i).head<3>();
    const auto v = data.S.col(i).tail<3>();
    const Eigen::Vector3d Fw = Ibar * w + h.cross(v);
    const Eigen::Vector3d Fv = m * v - h.cross(w);
    for (int j = 0; j <= i; ++j) {
      data.M(i, j) = data.M(j, i) =
          data.S.col(j).head<3>().dot(Fw) + data.S.col(j).tail<3>().dot(Fv);
    }
  }
}
}  // namespace

const Eigen::MatrixXd& MassMatrixFromKinematics(const ArmModel& model, ArmData& data) {
  BodyInertials(model, data);
  MassFromInertials(model, data);
  return data.M;
}

const Eigen::MatrixXd& MassMatrix(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q) {
  BodyKinematics(model, data, q);
  BodyInertials(model, data);
  MassFromInertials(model, data);
  return data.M;
}

namespace {
// C on the current kinematics and inertias; leaves the composite inertias in data.Ic.
void CoriolisFromInertias(const ArmModel& model, ArmData& data, const Eigen::VectorXd& qd) {
  const int n = model.dof();
  // Body velocities and Sdot_j = v_j x S_j.
  Vector6d v = Vector6d::Zero();
  for (int i = 0; i < n; ++i) {
    v += data.S.col(i) * qd[i];
    data.v[static_cast<size_t>(i)] = v;
    data.Sdot.col(i) = CrossMotion(v, data.S.col(i));
  }
  // C = sum_k J_k^T (I_k Jdot_k + B_k J_k), B = (crf(v) I - I crm(v) + crfbar(I v)) / 2; with
  // this B, Mdot - 2C is skew-symmetric and C qd equals the Coriolis/centrifugal force. The
  // columns of J_k are S_j (j <= k), so with composites Ic_m = sum_{k>=m} I_k, Bc_m likewise:
  // C_ij = S_i^T (Ic_m Sdot_j + Bc_m S_j), m = max(i, j).
  for (int k = n - 1; k >= 0; --k) {
    const size_t uk = static_cast<size_t>(k);
    const Matrix6d& Ik = data.I[uk];
    // P = I_k crm(v_k) by 3x3 blocks: I = [A, m cx; m cx^T, m 1], crm = [W, 0; U, W].
    const double mk = model.bodies[uk].mass;
    const Eigen::Matrix3d W = Skew(data.v[uk].head<3>()), U = Skew(data.v[uk].tail<3>());
    const Eigen::Matrix3d cx = Skew(data.com[uk]);
    const Eigen::Matrix3d cW = mk * cx * W;
    Matrix6d P;
    P.topLeftCorner<3, 3>().noalias() = Ik.topLeftCorner<3, 3>() * W + mk * cx * U;
    P.topRightCorner<3, 3>() = cW;
    P.bottomLeftCorner<3, 3>() = mk * U - cW;
    P.bottomRightCorner<3, 3>() = mk * W;
    Matrix6d& B = data.Bc[uk];
    B = -0.5 * (P + P.transpose());
    B += 0.5 * CrossForceBar(Ik * data.v[uk]);
    data.Ic[uk] = Ik;
    if (k + 1 < n) {
      data.Ic[uk] += data.Ic[uk + 1];
      B += data.Bc[uk + 1];
    }
  }
  for (int i = 0; i < n; ++i) {
    const size_t ui = static_cast<size_t>(i);
    // Row i for j <= i uses the composites of body i.
    const Eigen::Matrix<double, 1, 6> w = data.S.col(i).transpose() * data.Ic[ui];
    const Eigen::Matrix<double, 1, 6> b = data.S.col(i).transpose() * data.Bc[ui];
    for (int j = 0; j <= i; ++j) data.C(i, j) = w.dot(data.Sdot.col(j)) + b.dot(data.S.col(j));
    // Column i for rows above i uses the composites of body i too.
    const Vector6d y = data.Ic[ui] * data.Sdot.col(i) + data.Bc[ui] * data.S.col(i);
    for (int r = 0; r < i; ++r) data.C(r, i) = data.S.col(r).dot(y);
  }
}

// G from the composite mass moments: G_i = -S_i^T [sum m c x g; sum m g] over bodies >= i.
void GravityFromKinematics(const ArmModel& model, ArmData& data) {
  double m = 0.0;
  Eigen::Vector3d mc = Eigen::Vector3d::Zero();
  const Eigen::Vector3d& g = model.gravity;
  for (int i = model.dof() - 1; i >= 0; --i) {
    const size_t ui = static_cast<size_t>(i);
    m += model.bodies[ui].mass;
    mc += model.bodies[ui].mass * data.com[ui];
    data.G[i] = -data.S.col(i).head<3>().dot(mc.cross(g)) - m * data.S.col(i).tail<3>().dot(g);
  }
}
}  // namespace

const Eigen::MatrixXd& CoriolisMatrix(const ArmModel& model, ArmData& data,
                                      const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  BodyKinematics(model, data, q);
  BodyInertias(model, data);
  CoriolisFromInertias(model, data, qd);
  return data.C;
}

void ComputeKinematicTerms(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                           bool mass) {
  ForwardKinematics(model, data, q);
  TermsFromKinematics(model, data, mass);
}

void AdoptKinematics(ArmData& data, const ArmData& from) {
  data.oMb = from.oMb;  // same sizes: no allocation
  data.oMf = from.oMf;
  data.oMtip = from.oMtip;
  data.S = from.S;
}

void TermsFromKinematics(const ArmModel& model, ArmData& data, bool mass) {
  if (model.tip_frame >= 0) JacobianFromKinematics(model, data, -1);
  BodyInertials(model, data);
  if (mass) MassFromInertials(model, data);
  GravityFromKinematics(model, data);
}

const Eigen::VectorXd& BiasFromKinematics(const ArmModel& model, ArmData& data,
                                          const Eigen::VectorXd& qd) {
  RneaPass(model, data, qd, nullptr, 1.0);
  return data.tau;
}

const Eigen::VectorXd& MCGProduct(const ArmModel& model, ArmData& data, const Eigen::VectorXd& qd,
                                  const Eigen::VectorXd& w, const Eigen::VectorXd& a) {
  // Per body k: f_k = I_k (J_k a + Jdot_k w - g) + B_k (J_k w), B_k y = (v x* (I y) - I (v x y)
  // + y x* (I v)) / 2 (the B of CoriolisMatrix), then tau_i = S_i^T sum_{k >= i} f_k.
  const int n = model.dof();
  Vector6d v = Vector6d::Zero(), vw = Vector6d::Zero(), aw;
  aw << Eigen::Vector3d::Zero(), -model.gravity;
  for (int i = 0; i < n; ++i) {
    const size_t ui = static_cast<size_t>(i);
    const double m = model.bodies[ui].mass;
    const Eigen::Vector3d& c = data.com[ui];
    const Eigen::Matrix3d& Ic = data.Icom[ui];
    const auto S = data.S.col(i);
    v += S * qd[i];
    aw += S * a[i] + CrossMotion(v, S) * w[i];
    vw += S * w[i];
    const Vector6d Iv = ApplyInertia(m, c, Ic, v);
    const Vector6d Ivw = ApplyInertia(m, c, Ic, vw);
    const Vector6d Ivxvw = ApplyInertia(m, c, Ic, CrossMotion(v, vw));
    data.f[ui] =
        ApplyInertia(m, c, Ic, aw) + 0.5 * (CrossForce(v, Ivw) - Ivxvw + CrossForce(vw, Iv));
  }
  for (int i = n - 1; i >= 0; --i) {
    const size_t ui = static_cast<size_t>(i);
    data.tau[i] = data.S.col(i).dot(data.f[ui]);
    if (i > 0) data.f[ui - 1] += data.f[ui];
  }
  return data.tau;
}

void ComputeAllTerms(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd) {
  ForwardKinematics(model, data, q);
  if (model.tip_frame >= 0) JacobianFromKinematics(model, data, -1);
  BodyInertias(model, data);
  CoriolisFromInertias(model, data, qd);  // composites Ic as a by-product
  MassFromComposites(model, data);
  GravityFromKinematics(model, data);
}

Eigen::VectorXd ForwardDynamics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                                const Eigen::VectorXd& qd, const Eigen::VectorXd& tau) {
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(model.dof());
  const Eigen::VectorXd bias = InverseDynamics(model, data, q, qd, zero);
  const Eigen::MatrixXd& M = MassMatrix(model, data, q);
  return M.llt().solve(tau - bias);
}

Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond quat(R);
  if (quat.w() < 0) quat.coeffs() = -quat.coeffs();
  const Eigen::Vector3d u = quat.vec();
  const double s = u.norm();
  if (s < 1e-12) return (2.0 / quat.w()) * u;  // first order: angle ~ 2 s
  const double angle = 2.0 * std::atan2(s, quat.w());
  return (angle / s) * u;
}

Vector6d PoseError(const Eigen::Isometry3d& target, const Eigen::Isometry3d& current) {
  Vector6d e;
  e.head<3>() = target.translation() - current.translation();
  e.tail<3>() = LogSO3(target.linear() * current.linear().transpose());
  return e;
}

}  // namespace armlab
