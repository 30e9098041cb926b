// Kinematics and rigid-body dynamics of an ArmModel on a preallocated workspace (Pinocchio
// style: constant model, separate data, free functions). No allocation after ArmData is built.
//
// Conventions: spatial vectors are [angular; linear] internally. Jacobians returned to users
// are the geometric Jacobian of the tip (or any frame) in the base frame with rows
// [linear velocity of the frame origin (3); angular velocity (3)], as KDL's Twist is ordered.
// Dynamics: M(q) qdd + C(q, qd) qd + G(q) = tau, with gravity model.gravity (base frame).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "engine/model/model.h"

namespace armlab {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;

struct ArmData {
  explicit ArmData(const ArmModel& model);

  std::vector<Eigen::Isometry3d> oMb;  // body frames in the base frame (after ForwardKinematics)
  std::vector<Eigen::Isometry3d> oMf;  // model.frames in the base frame
  Eigen::Isometry3d oMtip = Eigen::Isometry3d::Identity();

  Matrix6Xd S;                        // joint motion axes, base frame at the base origin
  std::vector<Eigen::Vector3d> com;   // body CoMs in the base frame
  std::vector<Eigen::Matrix3d> Icom;  // rotational inertias about the CoMs, base axes
  std::vector<Matrix6d> I;            // spatial inertias, base frame at the base origin
  std::vector<Matrix6d> Bc;           // composite Coriolis factors (CoriolisMatrix)
  std::vector<Matrix6d> Ic;           // composite inertias
  std::vector<Vector6d> v, a, f;
  Matrix6Xd J;  // frame Jacobian result ([linear; angular])
  Matrix6Xd Sdot, tmp6n;
  Eigen::MatrixXd M, C;
  Eigen::VectorXd G, tau;
};

// Poses of every body and frame; fills data.oMb, data.oMf, data.oMtip and data.S.
void ForwardKinematics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q);

// ForwardKinematics for the bodies and one frame (-1: the tip) only, the same numbers for those:
// data.oMb, data.S, data.oMf[frame] (and data.oMtip when it is the tip). The other frames keep
// their older values.
void FrameForwardKinematics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                            int frame = -1);

// Pose of the tip frame (calls ForwardKinematics).
const Eigen::Isometry3d& TipPose(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q);

// Geometric Jacobian of frame `frame` (model.frames index; -1 = tip) in the base frame,
// rows [linear; angular]. Calls ForwardKinematics.
const Matrix6Xd& FrameJacobian(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                               int frame = -1);

// FrameJacobian's J on the kinematics `kin` holds (its last ForwardKinematics), into *J (6 x n):
// no second kinematics pass.
void FrameJacobianFromKinematics(const ArmModel& model, const ArmData& kin, int frame,
                                 Matrix6Xd* J);

// Jdot(q, qd) qd of FrameJacobian's J (same frame and reference point, rows [linear; angular]):
// the frame origin's classical acceleration and the angular acceleration at qdd = 0, so that
// d/dt (J qd) = J qdd + Jdot qd (Pinocchio's getFrameClassicalAcceleration, LOCAL_WORLD_ALIGNED;
// KDL's ChainJntToJacDotSolver, HYBRID). O(n), on the kinematics `kin` holds.
Vector6d FrameJdotQdFromKinematics(const ArmModel& model, const ArmData& kin,
                                   const Eigen::VectorXd& qd, int frame = -1);
// Both from one kinematics pass: J into data.J, Jdot qd returned.
Vector6d FrameJdotQd(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd, int frame = -1);

// Recursive Newton-Euler: tau = M qdd + C qd + G.
const Eigen::VectorXd& InverseDynamics(const ArmModel& model, ArmData& data,
                                       const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                       const Eigen::VectorXd& qdd);

// Joint-space inertia matrix (composite rigid body algorithm), symmetric.
const Eigen::MatrixXd& MassMatrix(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q);

// Coriolis/centrifugal matrix with Mdot - 2C skew-symmetric (Christoffel-consistent, computed
// from the bodies' spatial quantities: C = sum_k J_k^T (I_k Jdot_k + B_k J_k), evaluated with
// composite sums so that C_ij = S_i^T (Ic_m Sdot_j + Bc_m S_j), m = max(i, j)).
const Eigen::MatrixXd& CoriolisMatrix(const ArmModel& model, ArmData& data,
                                      const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

// The Coriolis/centrifugal torque vector C(q, qd) qd (Newton-Euler with qdd = 0, no gravity;
// what KDL's ChainDynParam::JntToCoriolis returns). Returns data.tau.
const Eigen::VectorXd& CoriolisTorques(const ArmModel& model, ArmData& data,
                                       const Eigen::VectorXd& q, const Eigen::VectorXd& qd);

// Gravity torques G(q).
const Eigen::VectorXd& GravityTorques(const ArmModel& model, ArmData& data,
                                      const Eigen::VectorXd& q);

// M(q) on the kinematics of the last ForwardKinematics(q) call (no second kinematics pass).
const Eigen::MatrixXd& MassMatrixFromKinematics(const ArmModel& model, ArmData& data);

// Everything a model-based controller needs at one state from one kinematics pass (Pinocchio's
// computeAllTerms): data.oMb, oMf, oMtip (FK), data.J (tip Jacobian, as FrameJacobian(-1)),
// data.M, data.C (as CoriolisMatrix) and data.G, equal to the separate functions to round-off.
void ComputeAllTerms(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                     const Eigen::VectorXd& qd);

// The same without C: FK, tip J, body inertias, G and (when mass) M at q.
void ComputeKinematicTerms(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                           bool mass = true);
// Its second half, on the FK data already holds (ComputeKinematicTerms = ForwardKinematics +
// TermsFromKinematics).
void TermsFromKinematics(const ArmModel& model, ArmData& data, bool mass = true);
// Copies the FK results (oMb, oMf, oMtip, S) of `from`, computed on a model with the same joints
// and frames (inertias may differ), into data: sharing one FK pass between two models of one
// arm. Allocation-free.
void AdoptKinematics(ArmData& data, const ArmData& from);

// tau = M(q) a + C(q, qd) w + G(q) in one O(n) pass (C as CoriolisMatrix, never formed: a
// Slotine-Li style Newton-Euler recursion), on the kinematics of the last ComputeKinematicTerms
// or ComputeAllTerms call at q. w = qd, a = 0 gives C qd + G; a = qdd the inverse dynamics.
// Returns data.tau.
const Eigen::VectorXd& MCGProduct(const ArmModel& model, ArmData& data, const Eigen::VectorXd& qd,
                                  const Eigen::VectorXd& w, const Eigen::VectorXd& a);

// The bias C(q, qd) qd + G(q) (Newton-Euler with qdd = 0) on the kinematics of the last
// ComputeKinematicTerms or ComputeAllTerms call at q: MCGProduct(qd, qd, 0) at about half its
// cost. Returns data.tau.
const Eigen::VectorXd& BiasFromKinematics(const ArmModel& model, ArmData& data,
                                          const Eigen::VectorXd& qd);

// Forward dynamics qdd = M^-1 (tau - C qd - G) (for tests and reference integration).
Eigen::VectorXd ForwardDynamics(const ArmModel& model, ArmData& data, const Eigen::VectorXd& q,
                                const Eigen::VectorXd& qd, const Eigen::VectorXd& tau);

// Pose error for IK and tracking: [p_target - p; log(R_target R^T)] in the base frame.
Vector6d PoseError(const Eigen::Isometry3d& target, const Eigen::Isometry3d& current);

// Rotation vector (axis * angle) of a rotation matrix, robust near 0 and pi.
Eigen::Vector3d LogSO3(const Eigen::Matrix3d& R);

}  // namespace armlab
