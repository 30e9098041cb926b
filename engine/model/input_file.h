// The one way armlab opens an input file (scenario, URDF, gain set, reference, CSV, a study's
// files, the window's settings): the path must name a regular file (a FIFO, a device, a socket
// or a directory is refused at once, without blocking on it), at most the kind's size cap, read
// whole before any parsing. Every loader calls ReadInputFile; the caps are below and in
// docs/headless.md ("Input files").
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "engine/model/model.h"

namespace armlab {

// Bad input file. A ModelError, so the command line exits 2 on it.
class InputFileError : public ModelError {
 public:
  using ModelError::ModelError;
};

// What a file is for: named in the messages ("the scenario file"), and its size cap.
struct InputKind {
  const char* what;
  std::size_t max_bytes;
};

constexpr std::size_t kMiB = std::size_t{1} << 20;
constexpr InputKind kScenarioFile{"scenario file", 16 * kMiB};
constexpr InputKind kUrdfFile{"URDF file", 64 * kMiB};
constexpr InputKind kGainSetFile{"gain-set file", 1 * kMiB};
constexpr InputKind kPoseCsvFile{"targets file", 256 * kMiB};
constexpr InputKind kTrajectoryCsvFile{"trajectory file", 256 * kMiB};
constexpr InputKind kTorqueCsvFile{"torque profile", 256 * kMiB};
constexpr InputKind kMetricsFile{"metrics file", 64 * kMiB};
constexpr InputKind kStudyFile{"study file", 256 * kMiB};
constexpr InputKind kSettingsFile{"settings file", 4 * kMiB};
// A reference holds 8 (1 + 3 n + 7) bytes a tick: 1.7 GB is 8.4 M ticks of a 6-joint arm,
// beyond what the work bound (scenario.h kDefaultMaxWork) lets a run build.
constexpr InputKind kReferenceFile{"reference file", 2048 * kMiB};

// The contents of `path`. Throws InputFileError naming the path and the kind when it does not
// exist or cannot be read, is not a regular file (says which: directory, FIFO, device,
// socket), or is larger than kind.max_bytes (before reading it).
std::string ReadInputFile(const std::string& path, const InputKind& kind);
// The same, but std::nullopt when nothing exists at `path` (an optional file).
std::optional<std::string> ReadInputFileIfExists(const std::string& path, const InputKind& kind);
// Throws like ReadInputFile when `path` exists and is not a regular file; does not read it.
// For a path checked before the work starts and read later.
void CheckInputFile(const std::string& path, const InputKind& kind);

// CRC-32 (IEEE 802.3, the one of zlib, gzip and PNG: CRC32("123456789") = 0xCBF43926) of
// `size` bytes, continuing from `crc` (0 to start). The checksum of armlab's binary files.
std::uint32_t Crc32(const void* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace armlab
