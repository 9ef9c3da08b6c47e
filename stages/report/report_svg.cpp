// One SVG per source: per lane the whole run after the prior window (min and max), a close-up
// of its first seconds with the AR(1) baseline, and the Allan deviation with its reading.
#include <cmath>

#include "analysis/allan_output.hpp"
#include "analysis/svg_plot.hpp"
#include "engine/table.hpp"
#include "report/report_model.hpp"

namespace driftflow::report {

namespace {

// Each envelope a band between its minimum and maximum.
plot::Series band(const Envelope& e, const std::string& label, const std::string& color) {
  plot::Series b{label, {}, {}, color};
  for (const auto& k : e.buckets()) {
    b.x.push_back(k.t);
    b.y.push_back(k.hi);
    b.y_lo.push_back(k.lo);
  }
  return b;
}

// The raw and compensated Allan deviations on one chart, with their intervals, and the noise
// terms of the raw one read off it (allan_output.hpp).
plot::Panel allan_panel(const LaneReport& l, const char* color) {
  return allan_output::allan_panel(
      l.account->info.name + ": Allan deviation",
      {{"raw", &l.allan_raw, "#777777"}, {"compensated", &l.allan_comp, color}}, l.unit,
      l.unit_text);
}

}  // namespace

std::string render_svg(const RunReport& r, std::size_t s) {
  static const char* colors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  std::vector<plot::Panel> panels;
  const auto& ids = r.lanes_of_source[s];
  for (std::size_t k = 0; k < ids.size(); ++k) {
    const LaneReport& l = r.lanes[ids[k]];
    const LaneAccumulator& a = *l.account;
    const char* color = colors[k % 6];
    const std::string time_label = std::isfinite(a.dt) ? "time (s)" : "row";
    // The lanes' unit: the column's, or the column's divided by its source's scale.
    const std::string unit =
        l.scale == 1.0 ? a.info.column : a.info.column + " / " + fmt(l.scale, 6);
    plot::Panel over;
    over.title = a.info.name + ": the whole run after the prior window (min and max)";
    over.x_label = time_label;
    over.y_label = unit;
    // The compensated band over the raw one and half transparent, so that neither hides the
    // other.
    over.series.push_back(band(a.env_raw, "raw", "#aaaaaa"));
    over.series.push_back(band(a.env_comp, "compensated", color));
    panels.push_back(std::move(over));

    plot::Panel zoom;
    zoom.title =
        a.info.name + ": the first " + fmt(r.zoom_seconds, 3) + " s after the prior window";
    zoom.x_label = time_label;
    zoom.y_label = unit;
    // The dashed baseline last, on top: where it follows the compensated curve its dashes
    // still show it.
    zoom.series.push_back({"raw", a.zt, a.zraw, "#aaaaaa"});
    zoom.series.push_back({"compensated", a.zt, a.zcomp, color});
    if (l.has_baseline) zoom.series.push_back({"AR(1) KF", a.zt, a.zbase, "#ff7f0e", true});
    panels.push_back(std::move(zoom));

    panels.push_back(allan_panel(l, color));
  }
  return plot::render_svg(r.pipeline + ": " + r.sources[s].device + " (" + r.sources[s].where + ")",
                          panels, 3, 560, 300);
}

}  // namespace driftflow::report
