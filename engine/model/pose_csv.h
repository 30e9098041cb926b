// Target poses from CSV: rows x,y,z,qw,qx,qy,qz (m, unit quaternion) in the chain's base frame,
// `#` comments and blank lines skipped, an optional header row of names (every cell a word,
// none a number: "nan" or "1e309" in the first row is an error, not a header) that gives the
// columns' order (the seven names, each once, in any order; another name is an error), a
// UTF-8 byte-order mark at the start ignored. Used by `armlab ik --targets`.
#pragma once

#include <Eigen/Geometry>
#include <istream>
#include <string>
#include <vector>

#include "engine/model/model.h"

namespace armlab {

// Throws ModelError naming `name`, the line and the column.
std::vector<Eigen::Isometry3d> ReadPoseCsv(std::istream& in, const std::string& name);

}  // namespace armlab
