#include "app/lab/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "app/lab/number_format.h"
#include "app/lab/output_dir.h"

namespace armlab::sim {
namespace {

const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd",
                         "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};

std::string Escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '<')
      out += "&lt;";
    else if (c == '>')
      out += "&gt;";
    else if (c == '&')
      out += "&amp;";
    else
      out += c;
  }
  return out;
}

std::string Num(double v) {
  char buf[32];
  if (v != 0.0 && (std::abs(v) < 1e-3 || std::abs(v) >= 1e5)) {
    std::snprintf(buf, sizeof buf, "%.3g", v);
  } else {
    std::snprintf(buf, sizeof buf, "%.6g", v);
  }
  return buf;
}

// Round tick values covering [lo, hi].
std::vector<double> Ticks(double lo, double hi, int target = 6) {
  std::vector<double> t;
  const double span = hi - lo;
  if (!(span > 0)) return {lo};
  const double raw = span / target;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  double step = mag;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * mag;
    if (step >= raw) break;
  }
  // Integer tick indices: `v += step` stalls when step is below the spacing of doubles near lo
  // (a nearly flat series far from 0), so count ticks instead and bound their number.
  const double k0 = std::ceil(lo / step), k1 = std::floor((hi + 1e-9 * span) / step);
  if (!std::isfinite(k0) || !std::isfinite(k1) || k1 - k0 > 4.0 * target) return {lo, hi};
  for (double k = k0; k <= k1; k += 1.0) {
    const double v = k * step;
    t.push_back(std::abs(v) < 1e-12 * span ? 0.0 : v);
  }
  return t;
}

// Indices to draw: per pixel bucket the first, min, max and last point.
std::vector<size_t> Decimate(const std::vector<double>& x, const std::vector<double>& y, double x0,
                             double x1, int buckets) {
  std::vector<size_t> out;
  const size_t n = std::min(x.size(), y.size());
  if (n <= static_cast<size_t>(4 * buckets)) {
    for (size_t i = 0; i < n; ++i) out.push_back(i);
    return out;
  }
  int cur = -1;
  size_t first = 0, imin = 0, imax = 0, last = 0;
  auto flush = [&]() {
    size_t idx[4] = {first, imin, imax, last};
    std::sort(idx, idx + 4);
    for (size_t k = 0; k < 4; ++k) {
      if (out.empty() || out.back() != idx[k]) out.push_back(idx[k]);
    }
  };
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(y[i])) continue;
    int b = static_cast<int>((x[i] - x0) / (x1 - x0) * buckets);
    b = std::clamp(b, 0, buckets - 1);
    if (b != cur) {
      if (cur >= 0) flush();
      cur = b;
      first = imin = imax = last = i;
    } else {
      last = i;
      if (y[i] < y[imin]) imin = i;
      if (y[i] > y[imax]) imax = i;
    }
  }
  if (cur >= 0) flush();
  return out;
}

}  // namespace

namespace {
constexpr int kLeft = 86, kRight = 190;  // plot margins (px)
}  // namespace

void DecimateForPlot(const std::vector<double>& x, const std::vector<double>& y,
                     std::vector<double>& x_out, std::vector<double>& y_out, int width) {
  x_out.clear();
  y_out.clear();
  const size_t n = std::min(x.size(), y.size());
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(y[i])) continue;
    x0 = std::min(x0, x[i]);
    x1 = std::max(x1, x[i]);
  }
  if (!(x1 > x0)) {  // fewer than two distinct x: nothing to thin
    x_out.assign(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(n));
    y_out.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return;
  }
  const std::vector<size_t> keep = Decimate(x, y, x0, x1, (width - kLeft - kRight) / 2);
  x_out.reserve(keep.size());
  y_out.reserve(keep.size());
  for (size_t i : keep) {
    x_out.push_back(x[i]);
    y_out.push_back(y[i]);
  }
}

void WriteSvg(const std::string& path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width, int panel_height) {
  const int top = 36, left = kLeft, right = kRight, bottom_gap = 46;
  const int height = top + static_cast<int>(panels.size()) * (panel_height + bottom_gap) + 10;
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" viewBox=\"0 0 " << width << " " << height << "\" font-family=\"sans-serif\">\n"
     << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
     << "<text x=\"" << width / 2 << "\" y=\"22\" text-anchor=\"middle\" font-size=\"16\">"
     << Escape(title) << "</text>\n";
  const int pw = width - left - right;
  for (size_t p = 0; p < panels.size(); ++p) {
    const PlotPanel& P = panels[p];
    const int y0 = top + static_cast<int>(p) * (panel_height + bottom_gap);
    const int ph = panel_height - 20;
    auto fy = [&](double v) { return P.log_y ? std::log10(v) : v; };
    double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin;
    double ymin = xmin, ymax = -xmin;
    for (const auto& s : P.series) {
      for (size_t i = 0; i < std::min(s.x.size(), s.y.size()); ++i) {
        if (!std::isfinite(s.y[i]) || (P.log_y && !(s.y[i] > 0))) continue;
        xmin = std::min(xmin, s.x[i]);
        xmax = std::max(xmax, s.x[i]);
        ymin = std::min(ymin, fy(s.y[i]));
        ymax = std::max(ymax, fy(s.y[i]));
      }
    }
    if (!std::isfinite(xmin)) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
    if (xmax - xmin <= 1e-9 * std::max(std::abs(xmin), std::abs(xmax)))
      xmax = xmin + std::max(1.0, std::abs(xmin));
    // A range below what doubles resolve at this magnitude is drawn as flat.
    if (ymax - ymin <= 1e-9 * std::max(std::abs(ymin), std::abs(ymax))) ymax = ymin;
    if (ymax <= ymin) {
      const double pad = ymin == 0 ? 1 : std::abs(ymin) * 0.1;
      ymin -= pad, ymax += pad;
    } else {
      const double pad = 0.05 * (ymax - ymin);
      ymin -= pad, ymax += pad;
    }
    auto X = [&](double v) { return left + (v - xmin) / (xmax - xmin) * pw; };
    auto Y = [&](double v) { return y0 + 20 + (1.0 - (v - ymin) / (ymax - ymin)) * ph; };
    os << "<text x=\"" << left << "\" y=\"" << y0 + 14
       << "\" font-size=\"13\" font-weight=\"bold\">" << Escape(P.title) << "</text>\n";
    os << "<rect x=\"" << left << "\" y=\"" << y0 + 20 << "\" width=\"" << pw << "\" height=\""
       << ph << "\" fill=\"none\" stroke=\"#444\"/>\n";
    for (double t : Ticks(xmin, xmax)) {
      os << "<line x1=\"" << X(t) << "\" x2=\"" << X(t) << "\" y1=\"" << y0 + 20 << "\" y2=\""
         << y0 + 20 + ph << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << X(t) << "\" y=\""
         << y0 + 34 + ph << "\" font-size=\"11\" text-anchor=\"middle\">" << Num(t) << "</text>\n";
    }
    const auto yt = P.log_y ? Ticks(std::floor(ymin), std::ceil(ymax), 6) : Ticks(ymin, ymax);
    for (double t : yt) {
      if (t < ymin || t > ymax) continue;
      const std::string label = P.log_y ? "1e" + Num(t) : Num(t);
      os << "<line x1=\"" << left << "\" x2=\"" << left + pw << "\" y1=\"" << Y(t) << "\" y2=\""
         << Y(t) << "\" stroke=\"#e4e4e4\"/>\n<text x=\"" << left - 6 << "\" y=\"" << Y(t) + 4
         << "\" font-size=\"11\" text-anchor=\"end\">" << label << "</text>\n";
    }
    os << "<text x=\"" << left + pw / 2 << "\" y=\"" << y0 + 48 + ph
       << "\" font-size=\"12\" text-anchor=\"middle\">" << Escape(P.x_label) << "</text>\n";
    os << "<text transform=\"translate(" << 18 << "," << y0 + 20 + ph / 2
       << ") rotate(-90)\" font-size=\"12\" text-anchor=\"middle\">" << Escape(P.y_label)
       << "</text>\n";
    for (size_t si = 0; si < P.series.size(); ++si) {
      const PlotSeries& s = P.series[si];
      const char* color = kColors[si % (sizeof kColors / sizeof *kColors)];
      os << "<polyline fill=\"none\" stroke=\"" << color << "\" stroke-width=\"1.3\""
         << (s.dashed ? " stroke-dasharray=\"6,3\"" : "") << " points=\"";
      for (size_t i : Decimate(s.x, s.y, xmin, xmax, pw / 2)) {  // 2 px buckets
        if (!std::isfinite(s.y[i]) || (P.log_y && !(s.y[i] > 0))) continue;
        char buf[56];
        char* e = WriteFixed1(buf, X(s.x[i]));
        *e++ = ',';
        e = WriteFixed1(e, Y(fy(s.y[i])));
        *e++ = ' ';
        os.write(buf, e - buf);
      }
      os << "\"/>\n";
      const int ly = y0 + 30 + static_cast<int>(si) * 17;
      os << "<line x1=\"" << left + pw + 12 << "\" x2=\"" << left + pw + 36 << "\" y1=\"" << ly
         << "\" y2=\"" << ly << "\" stroke=\"" << color << "\" stroke-width=\"2\""
         << (s.dashed ? " stroke-dasharray=\"6,3\"" : "") << "/>\n<text x=\"" << left + pw + 42
         << "\" y=\"" << ly + 4 << "\" font-size=\"11\">" << Escape(s.label) << "</text>\n";
    }
  }
  os << "</svg>\n";
  WriteTextFile(path, os.str());
}

}  // namespace armlab::sim

namespace armlab::sim {
namespace {

// Viridis-like ramp, t in [0, 1].
std::string Ramp(double t) {
  static const double k[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  t = std::clamp(t, 0.0, 1.0) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  char buf[16];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x",
                static_cast<int>(k[i][0] + f * (k[i + 1][0] - k[i][0])),
                static_cast<int>(k[i][1] + f * (k[i + 1][1] - k[i][1])),
                static_cast<int>(k[i][2] + f * (k[i + 1][2] - k[i][2])));
  return buf;
}

}  // namespace

void WriteHeatMapSvg(const std::string& path, const HeatMap& h) {
  const size_t nx = h.x_ticks.size(), ny = h.y_ticks.size();
  if (nx == 0 || ny == 0 || h.values.size() != nx * ny) {
    throw std::runtime_error("heat map " + path + ": values do not match the ticks");
  }
  const int left = 110, top = 56, cell_w = std::max(40, std::min(110, 640 / static_cast<int>(nx)));
  const int cell_h = std::max(24, std::min(80, 480 / static_cast<int>(ny)));
  const int pw = cell_w * static_cast<int>(nx), ph = cell_h * static_cast<int>(ny);
  const int width = left + pw + 150, height = top + ph + 70;
  bool log = h.log_scale;
  double lo = INFINITY, hi = -INFINITY;
  for (double v : h.values) {
    if (!std::isfinite(v)) continue;
    if (v <= 0) log = false;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  auto f = [&](double v) { return log ? std::log10(v) : v; };
  const double flo = std::isfinite(lo) ? f(lo) : 0.0, fhi = std::isfinite(hi) ? f(hi) : 1.0;
  auto norm = [&](double v) { return fhi > flo ? (f(v) - flo) / (fhi - flo) : 0.5; };
  std::ostringstream os;
  os << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
     << "\" viewBox=\"0 0 " << width << " " << height
     << "\" font-family=\"sans-serif\" stroke=\"none\">\n"
     << "<defs><pattern id=\"hatch\" width=\"8\" height=\"8\" patternUnits=\"userSpaceOnUse\">"
     << "<path d=\"M0,8 L8,0\" stroke=\"#999\" stroke-width=\"1\"/></pattern></defs>\n"
     << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
     << "<text stroke=\"none\" x=\"" << width / 2
     << "\" y=\"24\" text-anchor=\"middle\" font-size=\"14\">" << Escape(h.title) << "</text>\n";
  for (size_t iy = 0; iy < ny; ++iy) {
    for (size_t ix = 0; ix < nx; ++ix) {
      const double v = h.values[iy * nx + ix];
      const int x = left + static_cast<int>(ix) * cell_w, y = top + static_cast<int>(iy) * cell_h;
      const bool ok = std::isfinite(v);
      const double t = ok ? norm(v) : 0.0;
      os << "<rect x=\"" << x << "\" y=\"" << y << "\" width=\"" << cell_w << "\" height=\""
         << cell_h << "\" fill=\"" << (ok ? Ramp(t) : "url(#hatch)") << "\" stroke=\"white\"/>\n";
      os << "<text stroke=\"none\" x=\"" << x + cell_w / 2 << "\" y=\"" << y + cell_h / 2 + 4
         << "\" text-anchor=\"middle\" font-size=\"11\" fill=\""
         << (ok && t < 0.6 ? "white" : "black") << "\">" << (ok ? Num(v) : "failed") << "</text>\n";
    }
  }
  if (h.best < nx * ny) {
    const int x = left + static_cast<int>(h.best % nx) * cell_w;
    const int y = top + static_cast<int>(h.best / nx) * cell_h;
    os << "<rect x=\"" << x + 2 << "\" y=\"" << y + 2 << "\" width=\"" << cell_w - 4
       << "\" height=\"" << cell_h - 4
       << "\" fill=\"none\" stroke=\"#d62728\" stroke-width=\"3\"/>\n";
  }
  for (size_t ix = 0; ix < nx; ++ix) {
    os << "<text stroke=\"none\" x=\"" << left + static_cast<int>(ix) * cell_w + cell_w / 2
       << "\" y=\"" << top + ph + 18 << "\" text-anchor=\"middle\" font-size=\"12\">"
       << Escape(h.x_ticks[ix]) << "</text>\n";
  }
  for (size_t iy = 0; iy < ny; ++iy) {
    os << "<text stroke=\"none\" x=\"" << left - 8 << "\" y=\""
       << top + static_cast<int>(iy) * cell_h + cell_h / 2 + 4
       << "\" text-anchor=\"end\" font-size=\"12\">" << Escape(h.y_ticks[iy]) << "</text>\n";
  }
  os << "<text stroke=\"none\" x=\"" << left + pw / 2 << "\" y=\"" << top + ph + 42
     << "\" text-anchor=\"middle\" font-size=\"13\">" << Escape(h.x_label) << "</text>\n"
     << "<text transform=\"translate(22," << top + ph / 2
     << ") rotate(-90)\" text-anchor=\"middle\" font-size=\"13\">" << Escape(h.y_label)
     << "</text>\n";
  // Color bar.
  const int bx = left + pw + 30, bw = 18;
  for (int k = 0; k < 50; ++k) {
    os << "<rect x=\"" << bx << "\" y=\"" << top + ph - (k + 1) * ph / 50 << "\" width=\"" << bw
       << "\" height=\"" << ph / 50 + 1 << "\" fill=\"" << Ramp(k / 49.0) << "\"/>\n";
  }
  auto unf = [&](double t) {
    const double x = flo + t * (fhi - flo);
    return log ? std::pow(10.0, x) : x;
  };
  for (double t : {0.0, 0.5, 1.0}) {
    os << "<text stroke=\"none\" x=\"" << bx + bw + 5 << "\" y=\"" << top + ph - t * ph + 4
       << "\" font-size=\"11\">" << Num(unf(t)) << "</text>\n";
  }
  os << "<text stroke=\"none\" x=\"" << bx << "\" y=\"" << top - 8 << "\" font-size=\"11\">"
     << Escape(h.value_label) << (log ? " (log)" : "") << "</text>\n";
  if (h.best < nx * ny) {
    os << "<text stroke=\"none\" x=\"" << left << "\" y=\"" << height - 8
       << "\" font-size=\"11\" fill=\"#d62728\">red outline: the best point</text>\n";
  }
  os << "</svg>\n";
  std::ofstream out(path);
  if (!out) throw std::runtime_error("cannot write " + path);
  out << os.str();
  if (!out) throw std::runtime_error("cannot write " + path);
}

}  // namespace armlab::sim
