// Small SVG line charts for the tool's --plot output: stacked panels, linear or log axes.
//
// Threading: pure functions. Lifetime: plain values.
#pragma once

#include <string>
#include <vector>

namespace driftflow::cli {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color;  // any SVG colour
  bool dashed = false;
};

struct Panel {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
  std::vector<double> markers;  // vertical lines at these x
};

// One SVG document with the panels stacked. Long series are drawn as their per-pixel minimum
// and maximum, which keeps every spike visible and the file small. Non-finite points, and
// non-positive points on log axes, are left out.
std::string render_svg(const std::string& title, const std::vector<Panel>& panels, int width = 960,
                       int panel_height = 320);

}  // namespace driftflow::cli
