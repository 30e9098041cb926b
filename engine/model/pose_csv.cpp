#include "engine/model/pose_csv.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace armlab {
namespace {

const char* kFields[] = {"x", "y", "z", "qw", "qx", "qy", "qz"};

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t") - b + 1);
}

std::string Cut(const std::string& s) {
  return s.size() <= 40 ? s : s.substr(0, 40) + "... (" + std::to_string(s.size()) + " chars)";
}

// A header cell: a word, nothing strtod reads as a number (so not "nan", "inf", "1e309").
bool IsWord(const std::string& cell) {
  if (cell.empty() || !(std::isalpha(static_cast<unsigned char>(cell[0])) || cell[0] == '_'))
    return false;
  char* end = nullptr;
  std::strtod(cell.c_str(), &end);
  return end == cell.c_str();
}

}  // namespace

std::vector<Eigen::Isometry3d> ReadPoseCsv(std::istream& in, const std::string& name) {
  std::vector<Eigen::Isometry3d> poses;
  std::string line;
  int line_no = 0;
  bool first_data = true;
  int order[7] = {0, 1, 2, 3, 4, 5, 6};  // order[f]: the column of field f (by the header)
  auto fail = [&](const std::string& what) {
    throw ModelError(name + ": line " + std::to_string(line_no) + ": " + what);
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line_no == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const auto nb = line.find_first_not_of(" \t");
    if (nb == std::string::npos || line[nb] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(Trim(cell));
    if (line.back() == ',') cells.emplace_back();
    if (first_data) {
      first_data = false;
      bool header = true;
      for (const auto& c : cells) header = header && IsWord(c);
      if (header) {  // the columns by name, in any order: every name once, no other
        if (cells.size() != 7) {
          fail("the header has " + std::to_string(cells.size()) +
               " columns, expected the 7 names x,y,z,qw,qx,qy,qz (in any order)");
        }
        bool seen[7] = {};
        for (size_t c = 0; c < 7; ++c) {
          int f = 0;
          while (f < 7 && cells[c] != kFields[f]) ++f;
          if (f == 7) {
            fail("column " + std::to_string(c + 1) + " of the header: '" + Cut(cells[c]) +
                 "' is not one of x,y,z,qw,qx,qy,qz");
          }
          if (seen[f]) fail("the header names '" + cells[c] + "' twice");
          seen[f] = true;
          order[f] = static_cast<int>(c);
        }
        continue;
      }
    }
    if (cells.size() != 7) {
      fail("expected 7 columns (x,y,z,qw,qx,qy,qz), found " + std::to_string(cells.size()));
    }
    double v[7];
    for (size_t f = 0; f < 7; ++f) {
      const size_t c = static_cast<size_t>(order[f]);
      const char* s = cells[c].c_str();
      char* end = nullptr;
      v[f] = std::strtod(s, &end);
      // The whole cell (a NUL inside stops strtod, not the cell).
      if (end == s || end != s + cells[c].size() || !std::isfinite(v[f]) || std::abs(v[f]) > 1e6) {
        const bool nul = cells[c].find('\0') != std::string::npos;
        std::string shown = Cut(cells[c]);
        for (char& ch : shown) ch = ch == '\0' ? '?' : ch;
        fail("column " + std::to_string(c + 1) + " (" + kFields[f] +
             "): expected a finite number within 1e6, found '" + shown + "'" +
             (nul ? " (with a NUL byte)" : ""));
      }
    }
    Eigen::Quaterniond quat(v[3], v[4], v[5], v[6]);
    const double norm = quat.norm();
    if (std::abs(norm - 1.0) > 1e-3) {
      std::ostringstream msg;
      msg << "columns 4-7 (qw,qx,qy,qz): not a unit quaternion (norm " << norm << ")";
      fail(msg.str());
    }
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = quat.normalized().toRotationMatrix();
    T.translation() << v[0], v[1], v[2];
    poses.push_back(T);
  }
  if (in.bad()) throw ModelError(name + ": read error");
  if (poses.empty()) throw ModelError(name + ": no target poses");
  return poses;
}

}  // namespace armlab
