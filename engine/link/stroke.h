// Joint angles <-> wire values of the right arm on the upper board.
//
// Stroke tables map a joint angle (deg) to an actuator stroke (mm); the wire value is
// int16(100 * stroke) (0.01 mm). Slot numbers are the 0-based data-word indices of the
// board (aero_index in seed_r7's joint_settings.yaml):
//   slot 3 r_shoulder_p  100 T_shoulder_p(-deg)
//   slot 4 r_shoulder_r  100 T_shoulder_r(-deg)
//   slot 5 r_shoulder_y  -100 deg
//   slot 6 r_elbow       100 T_elbow_p(180 + deg)
//   slot 7 r_wrist_y     -100 deg
//   slots 8, 9 (differential wrist): s1 = T_wrist_r(deg_r), s2 = T_wrist_p(-deg_p),
//                        slot 8 = 100 (s1 - s2), slot 9 = 100 (s1 + s2)
// Angles are clamped to each table's range and wire values to int16.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "engine/link/frame.h"
#include "engine/link/real_limits.h"

namespace armlab::link {

constexpr int kSlotShoulderP = 3;
constexpr int kSlotShoulderR = 4;
constexpr int kSlotShoulderY = 5;
constexpr int kSlotElbow = 6;
constexpr int kSlotWristY = 7;
constexpr int kSlotWrist1 = 8;
constexpr int kSlotWrist2 = 9;

using SlotValues = std::array<std::int16_t, kSlots>;

// One angle -> stroke table: strictly increasing angles, strictly monotonic strokes
// (increasing or decreasing), piecewise-linear interpolation, clamped at both ends.
class StrokeTable {
 public:
  StrokeTable() = default;
  // CSV rows `angle_deg,stroke_mm` (spaces and CRLF tolerated, an optional header row).
  // Throws LinkError naming the file and the line.
  static StrokeTable Load(const std::string& path);
  static StrokeTable FromPoints(std::vector<double> angle_deg, std::vector<double> stroke_mm,
                                const std::string& name);
  // stroke = slope * angle over [lo, hi] deg (2 points).
  static StrokeTable Linear(double lo_deg, double hi_deg, double slope_mm_per_deg,
                            const std::string& name);

  double Stroke(double deg) const;    // clamped to [min_deg, max_deg]
  double Angle(double stroke) const;  // inverse, clamped to the stroke range
  double min_deg() const { return angle_.front(); }
  double max_deg() const { return angle_.back(); }
  const std::string& name() const { return name_; }
  std::size_t size() const { return angle_.size(); }

 private:
  void Validate();
  std::vector<double> angle_;
  std::vector<double> stroke_;
  bool increasing_ = true;
  std::string name_;
};

// The five tables of the right arm and the slot map.
class StrokeModel {
 public:
  // Reads shoulder_p.csv, shoulder_r.csv, elbow_p.csv, wrist_p.csv and wrist_r.csv from dir
  // (the user's seed_r7_description/csv). Throws LinkError naming the missing/bad file.
  static StrokeModel FromDirectory(const std::string& dir);
  // The built-in linear model used when no tables are given (the emulator's default):
  // stroke = slope * angle over the vendor tables' angle ranges, with slopes close to the
  // vendor's (mm/deg): shoulder_p -0.5 on [-20, 89], shoulder_r 0.55 on [0, 90],
  // elbow_p -0.24 on [0, 180], wrist_p 0.37 on [-20, 20], wrist_r -0.14 on [-30, 90].
  // It keeps the wire values in the real ranges but is NOT the real robot's calibration.
  static StrokeModel BuiltinLinear();

  // Writes slots 3..9 from the real joints (r_shoulder_p .. r_wrist_r); other slots as given.
  void ToSlots(const RealJoints& q, SlotValues* slots) const;
  RealJoints FromSlots(const SlotValues& slots) const;
  // One wire LSB in joint terms at q: per joint, the largest angle change (rad) that one unit
  // of any of its slots makes around ToSlots(q). The rounding of a command to the wire is at
  // most this (the emulator's audit allows no more).
  RealJoints WireLsb(const RealJoints& q) const;

  const std::string& description() const { return description_; }

  StrokeTable shoulder_p, shoulder_r, elbow_p, wrist_p, wrist_r;

 private:
  std::string description_;
};

// 0x21 servo on (1) or off (0) for the right arm's slots 3..9, every other slot kept: the one
// place the servo word is encoded (the link's enable, disable and exit paths).
std::size_t EncodeArmServo(bool on, std::uint8_t* out, std::size_t cap);

}  // namespace armlab::link
