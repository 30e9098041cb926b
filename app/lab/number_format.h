// Fast decimal output for the logs and plots (no locale, no printf parsing, no allocation).
//
// WriteSignificant: 10 significant digits, the precision of the project's former "%.10g" logs
// and far below what any logged quantity resolves (the tracking errors have columns of their
// own, so no error is ever read as the difference of two 10-digit values). The last digit is
// within one unit of the correctly rounded one (the scaling by 10^k is a double product);
// strtod of the text is within 1e-9 relative of the value. Fixed notation for 1e-5 <= |v| <
// 1e10, otherwise d.ddde-N; trailing zeros dropped; "nan", "inf", "-inf" as std::to_chars.
// WriteFixed1: one decimal (SVG coordinates in px).
#pragma once

#include <cstdint>

namespace armlab::sim {

// At most 24 characters are written; returns the end.
char* WriteSignificant(char* p, double v);
// At most 24 characters for |v| < 1e15 (larger or non-finite values: as WriteSignificant).
char* WriteFixed1(char* p, double v);

}  // namespace armlab::sim
