// Small SVG line charts for the report and the tool: stacked panels, linear or log axes.
// Internal to the library.
//
// Threading: pure functions. Lifetime: plain values.
#pragma once

#include <string>
#include <vector>

#include <driftflow/export.h>

DRIFTFLOW_INTERNAL_BEGIN

namespace driftflow::plot {

struct Series {
  std::string label;
  std::vector<double> x, y;
  std::string color;  // any SVG colour
  bool dashed = false;
  bool dotted = false;  // a reference line (a slope, a floor)
  // A band: when given, the area between y_lo and y is filled, half transparent, so that a band
  // under another stays visible (a min/max envelope). Drawn as it is, without the per-pixel
  // reduction of long lines.
  std::vector<double> y_lo = {};
};

// A point marked on the plot with a text beside it (a value read off a curve).
struct Label {
  double x = 0, y = 0;
  std::string text;
  std::string color = "#000";
};

struct Panel {
  std::string title, x_label, y_label;
  bool log_x = false, log_y = false;
  std::vector<Series> series;
  std::vector<double> markers;  // vertical lines at these x
  std::vector<Label> labels = {};
};

// One SVG document with the panels in a grid of `columns`, filled row by row; each panel is
// `panel_width` x `panel_height` pixels with its legend in its top right corner. Long series
// are drawn as their per-pixel minimum and maximum, which keeps every spike visible and the
// file small. Non-finite points, and non-positive points on log axes, are left out.
std::string render_svg(const std::string& title, const std::vector<Panel>& panels, int columns = 1,
                       int panel_width = 960, int panel_height = 320);

}  // namespace driftflow::plot

DRIFTFLOW_INTERNAL_END
