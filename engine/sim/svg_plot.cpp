#include "engine/sim/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "engine/sim/output_dir.h"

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

void WriteSvg(const std::string& path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width, int panel_height) {
  const int top = 36, left = 86, right = 190, bottom_gap = 46;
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
        char buf[48];
        std::snprintf(buf, sizeof buf, "%.1f,%.1f ", X(s.x[i]), Y(fy(s.y[i])));
        os << buf;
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
