// A reference on disk, so that the runs of a study that share a trajectory build it once
// (armlab sweep writes them, `armlab run --reference` reads them; session.h).
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>

#include "app/lab/session.h"

namespace armlab::sim {
namespace {

constexpr char kMagic[] = "armlab-reference 1\n";  // the layout's version: bump on any change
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
  std::ifstream urdf(s.urdf, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(urdf)), std::istreambuf_iterator<char>());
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
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw ScenarioError(tmp + ": cannot write the reference");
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
    PutDoubles(out, ref.t.data(), N);
    for (const auto* v : {&ref.q, &ref.qd, &ref.qdd})
      for (const Eigen::VectorXd& x : *v) PutDoubles(out, x.data(), static_cast<size_t>(n));
    for (const Eigen::Vector3d& p : ref.p) PutDoubles(out, p.data(), 3);
    for (const Eigen::Quaterniond& R : ref.R) PutDoubles(out, R.coeffs().data(), 4);
    if (!out.flush()) throw ScenarioError(tmp + ": cannot write the reference");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw ScenarioError(path + ": cannot write the reference (" + ec.message() + ")");
}

std::shared_ptr<const Reference> ReadReferenceFile(const std::string& path,
                                                   const std::string& key) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw ScenarioError(path + ": cannot open the reference file");
  std::string bytes(static_cast<size_t>(std::max<std::streamoff>(0, in.tellg())), '\0');
  in.seekg(0);
  if (!in.read(bytes.data(), static_cast<std::streamsize>(bytes.size()))) {
    throw ScenarioError(path + ": cannot read the reference file");
  }
  size_t at = 0;
  auto bad = [&](const std::string& what) {
    return ScenarioError(path + ": not a reference file armlab wrote (" + what + ")");
  };
  auto take = [&](void* dst, size_t size, const char* what) {
    if (bytes.size() - at < size) throw bad(std::string("truncated in ") + what);
    std::memcpy(dst, bytes.data() + at, size);
    at += size;
  };
  if (bytes.compare(0, kMagicSize, kMagic) != 0) throw bad("no armlab-reference 1 header");
  at = kMagicSize;
  std::uint64_t klen = 0, N = 0;
  take(&klen, sizeof klen, "the key's length");
  if (klen > bytes.size() - at) throw bad("truncated in the key");
  const bool same = bytes.compare(at, klen, key) == 0 && klen == key.size();
  at += klen;
  if (!same) return nullptr;  // built for another scenario
  std::int32_t n = 0;
  auto ref = std::make_shared<Reference>();
  take(&N, sizeof N, "the sample count");
  take(&n, sizeof n, "the joint count");
  take(&ref->dt, sizeof ref->dt, "dt");
  // (N at most the file's size: the length check below cannot overflow.)
  if (n < 1 || n > 64 || N == 0 || N > bytes.size() || !(ref->dt > 0)) {
    throw bad("sizes out of range");
  }
  // Every array's size follows from N and n: check the whole length before reading any.
  const size_t doubles = 4 + 1 + static_cast<size_t>(N) * (1 + 3 * static_cast<size_t>(n) + 3 + 4);
  if ((bytes.size() - at) != doubles * sizeof(double)) throw bad("the length does not match");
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
  return ref;
}

}  // namespace armlab::sim
