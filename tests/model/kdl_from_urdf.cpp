#include "kdl_from_urdf.h"

#include <urdf_parser/urdf_parser.h>

#include <kdl/tree.hpp>
#include <stdexcept>

namespace armlab::testing {
namespace {

KDL::Vector V(const urdf::Vector3& v) { return KDL::Vector(v.x, v.y, v.z); }
KDL::Frame F(const urdf::Pose& p) {
  return KDL::Frame(
      KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
      V(p.position));
}

KDL::Joint J(const urdf::Joint& j) {
  const KDL::Frame o = F(j.parent_to_joint_origin_transform);
  KDL::Vector axis = o.M * V(j.axis);
  axis.Normalize();
  switch (j.type) {
    case urdf::Joint::REVOLUTE:
    case urdf::Joint::CONTINUOUS:
      return KDL::Joint(j.name, o.p, axis, KDL::Joint::RotAxis);
    case urdf::Joint::PRISMATIC:
      return KDL::Joint(j.name, o.p, axis, KDL::Joint::TransAxis);
    default:
      return KDL::Joint(j.name, KDL::Joint::Fixed);
  }
}

KDL::RigidBodyInertia Inertia(const urdf::Link& l) {
  if (!l.inertial) return KDL::RigidBodyInertia();
  const urdf::Inertial& i = *l.inertial;
  const KDL::Frame o = F(i.origin);
  const KDL::RotationalInertia Ilocal(i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz);
  // Rotate the tensor about the CoM into the link frame.
  const KDL::RotationalInertia Ic =
      (o.M * KDL::RigidBodyInertia(0.0, KDL::Vector::Zero(), Ilocal)).getRotationalInertia();
  return KDL::RigidBodyInertia(i.mass, o.p, Ic);
}

void Add(KDL::Tree& tree, const urdf::Link& link) {
  for (const auto& child : link.child_links) {
    const urdf::Joint& j = *child->parent_joint;
    tree.addSegment(
        KDL::Segment(child->name, J(j), F(j.parent_to_joint_origin_transform), Inertia(*child)),
        link.name);
    Add(tree, *child);
  }
}

}  // namespace

KDL::Chain KdlChainFromUrdf(const std::string& xml, const std::string& base,
                            const std::string& tip) {
  const urdf::ModelInterfaceSharedPtr m = urdf::parseURDF(xml);
  if (!m) throw std::runtime_error("KdlChainFromUrdf: parse failed");
  KDL::Tree tree(m->getRoot()->name);
  Add(tree, *m->getRoot());
  KDL::Chain chain;
  if (!tree.getChain(base, tip, chain)) throw std::runtime_error("KdlChainFromUrdf: no chain");
  return chain;
}

}  // namespace armlab::testing
