// The peer's view of our model: a KDL chain built from an ArmModel (one segment per body, with
// its inertia; the tip as a fixed segment), shared by the benchmarks that compare with KDL.
#pragma once

#include <Eigen/Geometry>
#include <kdl/chain.hpp>

#include "engine/model/model.h"

namespace armlab::bench {

inline KDL::Frame ToKdl(const Eigen::Isometry3d& T) {
  KDL::Rotation R(T(0, 0), T(0, 1), T(0, 2), T(1, 0), T(1, 1), T(1, 2), T(2, 0), T(2, 1), T(2, 2));
  return KDL::Frame(R, KDL::Vector(T(0, 3), T(1, 3), T(2, 3)));
}

inline Eigen::Isometry3d FromKdl(const KDL::Frame& F) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) T(i, j) = F.M(i, j);
    T(i, 3) = F.p(i);
  }
  return T;
}

inline KDL::Chain KdlChain(const ArmModel& m) {
  KDL::Chain chain;
  for (int i = 0; i < m.dof(); ++i) {
    const Joint& j = m.joints[static_cast<size_t>(i)];
    const Body& b = m.bodies[static_cast<size_t>(i)];
    const KDL::Frame o = ToKdl(j.origin);
    const Eigen::Vector3d a = j.origin.linear() * j.axis;
    const KDL::Joint kj(
        j.name, o.p, KDL::Vector(a.x(), a.y(), a.z()),
        j.type == JointType::kPrismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
    const KDL::RotationalInertia I(b.inertia(0, 0), b.inertia(1, 1), b.inertia(2, 2),
                                   b.inertia(0, 1), b.inertia(0, 2), b.inertia(1, 2));
    chain.addSegment(KDL::Segment(
        b.name, kj, o,
        KDL::RigidBodyInertia(b.mass, KDL::Vector(b.com.x(), b.com.y(), b.com.z()), I)));
  }
  chain.addSegment(KDL::Segment("tip", KDL::Joint(KDL::Joint::Fixed), ToKdl(m.tip().placement)));
  return chain;
}

}  // namespace armlab::bench
