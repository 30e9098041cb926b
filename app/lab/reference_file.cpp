// A reference on disk, so that the runs of a study that share a trajectory build it once
// (armlab sweep writes them, `armlab run --reference` reads them; session.h).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "app/lab/session.h"
#include "engine/model/input_file.h"

namespace armlab::sim {
namespace {

// The layout's version: bump on any change. 2: a CRC-32 of everything before it at the end.
constexpr char kMagic[] = "armlab-reference 2\n";
constexpr size_t kMagicSize = sizeof kMagic - 1;

nlohmann::json Vec(const Eigen::VectorXd& v) {
  return nlohmann::json(std::vector<double>(v.data(), v.data() + v.size()));
}

// FNV-1a: a stable 64-bit digest (std::hash promises nothing across builds).
std::uint64_t Fnv1a(const std::string& s) {
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ULL;
  return h;
}

template <typename T>
void Put(std::ostream& out, const T& v) {
  out.write(reinterpret_cast<const char*>(&v), sizeof v);
}
void PutDoubles(std::ostream& out, const double* p, size_t n) {
  out.write(reinterpret_cast<const char*>(p), static_cast<std::streamsize>(n * sizeof(double)));
}

}  // namespace

std::string ReferenceKey(const Scenario& s) {
  // The arm as read from disk: its path, and a digest of its contents (an edited URDF is
  // another arm even at the same path).
  const std::string text = ReadInputFile(s.urdf, kUrdfFile);
  char digest[17];
  std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(Fnv1a(text)));
  const TrajectorySpec& tr = s.trajectory;
  nlohmann::json waypoints = nlohmann::json::array();
  for (const Waypoint& w : tr.waypoints) {
    waypoints.push_back(
        {{"t", w.time_s}, {"p", Vec(w.position_m)}, {"rpy", Vec(w.rpy_deg)}, {"q", Vec(w.q_rad)}});
  }
  const nlohmann::json key = {{"urdf", s.urdf},
                              {"urdf_bytes", text.size()},
                              {"urdf_fnv1a", digest},
                              {"base", s.base},
                              {"tip", s.tip},
                              {"gravity", s.gravity},
                              {"duration_s", s.duration_s},
                              {"control_hz", s.rates.control_hz},
                              {"trajectory",
                               {{"kind", static_cast<int>(tr.kind)},
                                {"center", Vec(tr.center_m)},
                                {"radius", tr.radius_m},
                                {"omega", tr.omega_rad_s},
                                {"rise", tr.rise_m_s},
                                {"rpy", Vec(tr.rpy_deg)},
                                {"waypoints", waypoints}}},
                              {"ik",
                               {{"respect_limits", s.ik.respect_limits},
                                {"null_space", s.ik.null_space},
                                {"null_space_weight", s.ik.null_space_weight},
                                {"rest_q", Vec(s.ik.rest_q_rad)}}}};
  return key.dump();  // doubles in their shortest round-trip form: equal keys, equal inputs
}

std::string ReferenceFileName(const std::string& key) {
  char name[40];
  std::snprintf(name, sizeof name, "reference_%016llx.bin",
                static_cast<unsigned long long>(Fnv1a(key)));
  return name;
}

void WriteReferenceFile(const std::string& path, const Reference& ref, const std::string& key) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream file(tmp, std::ios::binary | std::ios::trunc);
    if (!file) throw ScenarioError(tmp + ": cannot write the reference");
    std::ostringstream out;
    const std::uint64_t N = ref.size(), klen = key.size();
    const std::int32_t n = N ? static_cast<std::int32_t>(ref.q[0].size()) : 0;
    out.write(kMagic, kMagicSize);
    Put(out, klen);
    out.write(key.data(), static_cast<std::streamsize>(klen));
    Put(out, N);
    Put(out, n);
    Put(out, ref.dt);
    for (double v : {ref.ik_max_position_error_m, ref.ik_max_rotation_error_rad, ref.ik_time_s,
                     ref.outside_limits_rad}) {
      Put(out, v);
    }
    Put(out, static_cast<std::int64_t>(ref.ik_iterations));
    // Every tick (a held tail written out: the file's layout is one sample per tick).
    for (std::uint64_t k = 0; k < N; ++k) {
      const double t = k < ref.stored() ? ref.t[k] : static_cast<double>(k) * ref.dt;
      PutDoubles(out, &t, 1);
    }
    for (const auto* v : {&ref.q, &ref.qd, &ref.qdd})
      for (std::uint64_t k = 0; k < N; ++k)
        PutDoubles(out, (*v)[ref.Sample(k)].data(), static_cast<size_t>(n));
    for (std::uint64_t k = 0; k < N; ++k) PutDoubles(out, ref.p[ref.Sample(k)].data(), 3);
    for (std::uint64_t k = 0; k < N; ++k) PutDoubles(out, ref.R[ref.Sample(k)].coeffs().data(), 4);
    const std::string body = out.str();
    const std::uint32_t crc = Crc32(body.data(), body.size());
    file.write(body.data(), static_cast<std::streamsize>(body.size()));
    Put(file, crc);
    if (!file.flush()) throw ScenarioError(tmp + ": cannot write the reference");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw ScenarioError(path + ": cannot write the reference (" + ec.message() + ")");
}

std::shared_ptr<const Reference> ReadReferenceFile(const std::string& path,
                                                   const std::string& key) {
  return ParseReferenceFile(ReadInputFile(path, kReferenceFile), path, key);
}

std::shared_ptr<const Reference> ParseReferenceFile(const std::string& bytes,
                                                    const std::string& path,
                                                    const std::string& key) {
  size_t at = 0;
  auto bad = [&](const std::string& what) {
    return ScenarioError(path + ": not a reference file armlab wrote (" + what + ")");
  };
  if (bytes.compare(0, kMagicSize, kMagic) != 0) throw bad("no armlab-reference 2 header");
  // The checksum first: a damaged file is refused, never read as another key or as numbers.
  std::uint32_t crc = 0;
  if (bytes.size() < kMagicSize + sizeof crc) throw bad("truncated before its checksum");
  const size_t body = bytes.size() - sizeof crc;
  std::memcpy(&crc, bytes.data() + body, sizeof crc);
  if (Crc32(bytes.data(), body) != crc) {
    throw ScenarioError(path +
                        ": the reference file is damaged or truncated (its CRC-32 does not "
                        "match); delete it and rerun, or run without --reference");
  }
  auto take = [&](void* dst, size_t size, const char* what) {
    if (body - at < size) throw bad(std::string("truncated in ") + what);
    std::memcpy(dst, bytes.data() + at, size);
    at += size;
  };
  at = kMagicSize;
  std::uint64_t klen = 0, N = 0;
  take(&klen, sizeof klen, "the key's length");
  if (klen > body - at) throw bad("truncated in the key");
  const bool same = bytes.compare(at, klen, key) == 0 && klen == key.size();
  at += klen;
  if (!same) return nullptr;  // built for another scenario
  std::int32_t n = 0;
  auto ref = std::make_shared<Reference>();
  take(&N, sizeof N, "the sample count");
  take(&n, sizeof n, "the joint count");
  take(&ref->dt, sizeof ref->dt, "dt");
  // (N at most the file's size: the length check below cannot overflow.)
  if (n < 1 || n > 64 || N == 0 || N > bytes.size() || !(ref->dt > 0) || !std::isfinite(ref->dt)) {
    throw bad("sizes out of range");
  }
  // Every array's size follows from N and n: check the whole length before reading any.
  const size_t doubles = 4 + 1 + static_cast<size_t>(N) * (1 + 3 * static_cast<size_t>(n) + 3 + 4);
  if ((body - at) != doubles * sizeof(double)) throw bad("the length does not match");
  // The rate and length the key was made for (a writer's error, not the scenario's).
  const nlohmann::json kj = nlohmann::json::parse(key, nullptr, false);
  if (kj.is_object() && kj.contains("control_hz") && kj["control_hz"].is_number() &&
      kj.contains("duration_s") && kj["duration_s"].is_number()) {
    const double hz = kj["control_hz"].get<double>(), dt = 1.0 / hz;
    const double ticks = std::round(kj["duration_s"].get<double>() / dt);
    if (std::abs(ref->dt - dt) > 1e-12 * dt || static_cast<double>(N) != ticks) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "dt %.17g s and %llu samples, but its key says rates.control_hz %.17g "
                    "(dt %.17g s) and %.17g samples",
                    ref->dt, static_cast<unsigned long long>(N), hz, dt, ticks);
      throw ScenarioError(path + ": the reference file contradicts its own key: " + why);
    }
  }
  take(&ref->ik_max_position_error_m, sizeof(double), "the header");
  take(&ref->ik_max_rotation_error_rad, sizeof(double), "the header");
  take(&ref->ik_time_s, sizeof(double), "the header");
  take(&ref->outside_limits_rad, sizeof(double), "the header");
  std::int64_t iterations = 0;
  take(&iterations, sizeof iterations, "the header");
  ref->ik_iterations = static_cast<long>(iterations);
  const size_t count = static_cast<size_t>(N);
  ref->t.resize(count);
  take(ref->t.data(), count * sizeof(double), "t");
  for (auto* v : {&ref->q, &ref->qd, &ref->qdd}) {
    v->assign(count, Eigen::VectorXd(n));
    for (Eigen::VectorXd& x : *v) take(x.data(), static_cast<size_t>(n) * sizeof(double), "q");
  }
  ref->p.resize(count);
  for (Eigen::Vector3d& p : ref->p) take(p.data(), 3 * sizeof(double), "p");
  ref->R.resize(count);
  for (Eigen::Quaterniond& R : ref->R) take(R.coeffs().data(), 4 * sizeof(double), "R");
  // No NaN or inf anywhere (a run would report null figures), unit quaternions.
  auto finite = [&](const char* what, const double* p, size_t m, size_t k) {
    for (size_t i = 0; i < m; ++i) {
      if (!std::isfinite(p[i])) {
        throw ScenarioError(path + ": the reference file holds a " +
                            (std::isnan(p[i]) ? "NaN" : "non-finite number") + " in " + what +
                            " at sample " + std::to_string(k));
      }
    }
  };
  const double header[] = {ref->ik_max_position_error_m, ref->ik_max_rotation_error_rad,
                           ref->ik_time_s, ref->outside_limits_rad};
  finite("the header", header, 4, 0);
  if (iterations < 0) throw bad("a negative iteration count");
  for (size_t k = 0; k < count; ++k) {
    finite("t", &ref->t[k], 1, k);
    finite("q", ref->q[k].data(), static_cast<size_t>(n), k);
    finite("qd", ref->qd[k].data(), static_cast<size_t>(n), k);
    finite("qdd", ref->qdd[k].data(), static_cast<size_t>(n), k);
    finite("p", ref->p[k].data(), 3, k);
    finite("R", ref->R[k].coeffs().data(), 4, k);
    if (std::abs(ref->R[k].squaredNorm() - 1.0) > 1e-9) {
      throw ScenarioError(path + ": the reference file holds a rotation R that is not a unit " +
                          "quaternion at sample " + std::to_string(k));
    }
  }
  return ref;
}

}  // namespace armlab::sim
