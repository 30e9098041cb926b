#include "app/lab/number_format.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstring>

namespace armlab::sim {
namespace {

constexpr int kDigits = 10;
constexpr std::uint64_t kLow = 1000000000ULL;  // 10^(kDigits - 1)
constexpr std::uint64_t kHigh = 10 * kLow;

// 10^k for k in [-308, 308] (std::pow, correctly rounded to within an ulp). Filled before main
// (nothing formats numbers during static initialisation), so a lookup needs no guard check.
const std::array<double, 617> kPow10 = [] {
  std::array<double, 617> t{};
  for (int k = -308; k <= 308; ++k) t[static_cast<size_t>(k + 308)] = std::pow(10.0, k);
  return t;
}();

// round(v 10^k) for v > 0; the product is formed in at most two steps so that neither
// overflows nor underflows for any finite v.
inline std::uint64_t Scaled(double v, int k) {
  if (k > 300) {
    v *= 1e300;
    k -= 300;
  } else if (k < -300) {
    v *= 1e-300;
    k += 300;
  }
  return static_cast<std::uint64_t>(v * kPow10[static_cast<size_t>(k + 308)] + 0.5);
}

char* WriteUnsigned(char* p, std::uint64_t u) {
  char d[20];
  int n = 0;
  do {
    d[n++] = static_cast<char>('0' + u % 10);
    u /= 10;
  } while (u != 0);
  while (n > 0) *p++ = d[--n];
  return p;
}

// "00" .. "99".
constexpr char kPairs[201] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

// x < 100000 as exactly 5 digits (32-bit arithmetic, two digits a step).
inline void Five(char* d, std::uint32_t x) {
  const std::uint32_t a = x / 10000, r = x % 10000;
  d[0] = static_cast<char>('0' + a);
  std::memcpy(d + 1, kPairs + 2 * (r / 100), 2);
  std::memcpy(d + 3, kPairs + 2 * (r % 100), 2);
}

// floor(log10 v) for a positive v, from its binary exponent: never above the true value, at
// most one below. floor(e2 log10 2) = (e2 78913) >> 18 exactly for |e2| <= 1650 (the
// identity Ryu's log10Pow2 uses; the arithmetic shift floors negative products), and log10 v
// lies in [e2 log10 2, (e2 + 1) log10 2).
inline int DecimalExponentEstimate(double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof bits);
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  if (biased == 0) {  // subnormal
    int e2 = 0;
    std::frexp(v, &e2);
    return static_cast<int>(std::floor((e2 - 1) * 0.30102999566398120));
  }
  return ((biased - 1023) * 78913) >> 18;
}

}  // namespace

char* WriteSignificant(char* p, double v) {
  if (!std::isfinite(v)) return std::to_chars(p, p + 24, v).ptr;
  if (v == 0.0) {
    *p++ = '0';
    return p;
  }
  if (v < 0.0) {
    *p++ = '-';
    v = -v;
  }
  int e = DecimalExponentEstimate(v);
  // The estimate is one low for about a third of the values: corrected here by one comparison
  // with the table's 10^(e+1), so that one product usually suffices (the loop below still
  // catches a v that rounds up into the next decade, and any estimate the comparison misses).
  // (Subnormals, e below -309, have no table entry for 10^(e+1): the loop alone corrects
  // them, as before.)
  if (e >= -309 && e < 308 && v >= kPow10[static_cast<size_t>(e + 1 + 308)]) ++e;
  std::uint64_t m = Scaled(v, kDigits - 1 - e);
  while (m >= kHigh) {  // the estimate was one low, and/or v rounds up to the next decade
    ++e;
    m = Scaled(v, kDigits - 1 - e);
  }
  if (m < kLow) m = kLow;  // guard: v >= 10^e makes v 10^(9 - e) >= 10^9 up to an ulp
  // The digits, then '0' padding so that the fixed-size copies below never read past them.
  char d[32];
  std::memset(d + kDigits, '0', sizeof d - kDigits);
  Five(d, static_cast<std::uint32_t>(m / 100000));
  Five(d + 5, static_cast<std::uint32_t>(m % 100000));
  int nd = kDigits;
  while (nd > 1 && d[nd - 1] == '0') --nd;
  if (e >= -5 && e < kDigits) {
    // Fixed notation (at most 16 characters after the sign), composed with fixed-size copies
    // in a local buffer and stored with one: no per-character loop.
    char out[32];
    int len;
    if (e >= 0) {  // d[0..e] (zeros past nd are the trimmed ones), then '.' and d[e+1..nd)
      std::memcpy(out, d, 16);
      std::memcpy(out + e + 2, d + e + 1, 16);
      out[e + 1] = '.';
      len = nd > e + 1 ? nd + 1 : e + 1;
    } else {  // "0." and -e-1 zeros, then d[0..nd)
      std::memcpy(out, "0.000000", 8);
      std::memcpy(out + 1 - e, d, 16);
      len = 1 - e + nd;
    }
    std::memcpy(p, out, 23);  // with the sign at most 24 bytes, as the header promises
    return p + len;
  }
  *p++ = d[0];
  if (nd > 1) {
    *p++ = '.';
    for (int i = 1; i < nd; ++i) *p++ = d[i];
  }
  *p++ = 'e';
  if (e < 0) {
    *p++ = '-';
    e = -e;
  }
  return WriteUnsigned(p, static_cast<std::uint64_t>(e));
}

char* WriteFixed1(char* p, double v) {
  if (!std::isfinite(v) || std::abs(v) >= 1e15) return WriteSignificant(p, v);
  const double t = v * 10.0;
  long long r = static_cast<long long>(t < 0.0 ? t - 0.5 : t + 0.5);
  if (r < 0) {
    *p++ = '-';
    r = -r;
  }
  p = WriteUnsigned(p, static_cast<std::uint64_t>(r / 10));
  *p++ = '.';
  *p++ = static_cast<char>('0' + r % 10);
  return p;
}

}  // namespace armlab::sim
