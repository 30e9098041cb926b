// Our own URDF -> KDL conversion for the cross-checks, straight from urdfdom (independent of
// armlab's loader): one KDL segment per URDF link, fixed joints as KDL fixed joints.
#pragma once

#include <kdl/chain.hpp>
#include <string>

namespace armlab::testing {

KDL::Chain KdlChainFromUrdf(const std::string& xml, const std::string& base,
                            const std::string& tip);

}  // namespace armlab::testing
