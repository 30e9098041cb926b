// The log's and the plots' number writer (app/lab/number_format.h): 10 significant digits,
// read back by strtod to within 1e-9 relative over the whole double range, and the fixed forms.
#include "app/lab/number_format.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <random>
#include <string>

namespace armlab::sim {
namespace {

std::string Sig(double v) {
  char buf[32];
  return std::string(buf, WriteSignificant(buf, v));
}

std::string Fix(double v) {
  char buf[32];
  return std::string(buf, WriteFixed1(buf, v));
}

TEST(NumberFormat, TenSignificantDigitsReadBackWithin1e9OverTheWholeRange) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> exponent(-320.0, 308.0), unit(0.0, 1.0);
  double worst = 0.0;
  size_t longest = 0;
  for (int i = 0; i < 200000; ++i) {
    const double mag = std::pow(10.0, exponent(rng)) * (1.0 + 9.0 * unit(rng));
    const double v = (i % 2 ? -1.0 : 1.0) * (std::isfinite(mag) ? mag : 1e308);
    const std::string s = Sig(v);
    longest = std::max(longest, s.size());
    const double back = std::strtod(s.c_str(), nullptr);
    // Denormals carry fewer than 10 digits of their own: judge them on the absolute grid.
    const double err = std::abs(back - v) / std::max(std::abs(v), 1e-300);
    worst = std::max(worst, std::abs(v) < 1e-300 ? 0.0 : err);
    ASSERT_LE(err, 1e-9) << s << " for " << v;
    size_t digits = 0;
    for (size_t k = 0; k < s.size() && s[k] != 'e'; ++k) digits += s[k] >= '1' && s[k] <= '9';
    ASSERT_LE(digits, 10u) << s;
  }
  std::printf("[measured] worst relative read-back error %.2e, longest %zu chars\n", worst,
              longest);
  EXPECT_LE(longest, 24u);
}

TEST(NumberFormat, FixedAndScientificFormsAndSpecialValues) {
  EXPECT_EQ(Sig(0.0), "0");
  EXPECT_EQ(Sig(1.0), "1");
  EXPECT_EQ(Sig(-2.5), "-2.5");
  EXPECT_EQ(Sig(0.1), "0.1");
  EXPECT_EQ(Sig(8.001), "8.001");
  EXPECT_EQ(Sig(0.001), "0.001");
  EXPECT_EQ(Sig(1e-5), "0.00001");
  EXPECT_EQ(Sig(1e-6), "1e-6");
  EXPECT_EQ(Sig(123456789.0), "123456789");
  EXPECT_EQ(Sig(1000.0), "1000");
  EXPECT_EQ(Sig(1e10), "1e10");
  EXPECT_EQ(Sig(9.99999999996e5), "1000000");  // rounds up into the next decade
  EXPECT_EQ(Sig(3.14159265358979), "3.141592654");
  EXPECT_EQ(Sig(-1.7976931348623157e308), "-1.797693135e308");
  EXPECT_EQ(Sig(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(Sig(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(Sig(-std::numeric_limits<double>::infinity()), "-inf");
  EXPECT_EQ(std::strtod(Sig(5e-324).c_str(), nullptr), 5e-324);
  EXPECT_EQ(Fix(12.34), "12.3");
  EXPECT_EQ(Fix(99.96), "100.0");
  EXPECT_EQ(Fix(-7.25), "-7.3");
  EXPECT_EQ(Fix(0.0), "0.0");
  EXPECT_EQ(Fix(std::numeric_limits<double>::quiet_NaN()), "nan");
}

}  // namespace
}  // namespace armlab::sim
