// A small SVG line-plot writer for the headless reports: stacked panels, several series each,
// axes with round tick values, a legend, min/max decimation so that long 1 kHz runs stay small.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace armlab::sim {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  bool dashed = false;
};

struct PlotPanel {
  std::string title;
  std::string x_label, y_label;
  std::vector<PlotSeries> series;
  bool log_y = false;  // log10 axis (non-positive values are skipped)
};

// The points of a series that WriteSvg (at this width) draws, in order: per 2-pixel bucket of
// the series' own x range the first, min, max and last finite point. For a series built from
// a long log column (8000 rows at 1 kHz) it keeps at most 4 points a bucket, so a panel holds
// ~1,700 points a series instead of the whole column; WriteSvg draws the same polyline from
// them when the panel's x range is the series' own (every series on one time axis).
void DecimateForPlot(const std::vector<double>& x, const std::vector<double>& y,
                     std::vector<double>& x_out, std::vector<double>& y_out, int width = 960);

// Writes the panels stacked vertically into one SVG file. Throws std::runtime_error on I/O.
void WriteSvg(const std::string& path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width = 960, int panel_height = 250);

// A grid of values as colored cells (studies over two parameters): rows are y_ticks (top row
// the first), columns x_ticks; values row-major, NaN drawn as a hatched "failed" cell. The
// color scale is log10 when log_scale and every value is positive; each cell shows its value.
struct HeatMap {
  std::string title, x_label, y_label, value_label;
  std::vector<std::string> x_ticks, y_ticks;
  std::vector<double> values;  // y_ticks.size() * x_ticks.size()
  bool log_scale = true;
  size_t best = SIZE_MAX;  // cell outlined as the best (SIZE_MAX: none)
};
void WriteHeatMapSvg(const std::string& path, const HeatMap& map);

}  // namespace armlab::sim
