// A small SVG line-plot writer for the headless reports: stacked panels, several series each,
// axes with round tick values, a legend, min/max decimation so that long 1 kHz runs stay small.
#pragma once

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

// Writes the panels stacked vertically into one SVG file. Throws std::runtime_error on I/O.
void WriteSvg(const std::string& path, const std::string& title,
              const std::vector<PlotPanel>& panels, int width = 960, int panel_height = 250);

}  // namespace armlab::sim
