#include "analysis/svg_plot.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace driftflow::plot {

namespace {

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// Ticks at 1, 2 or 5 times a power of ten, about `target` of them.
std::vector<double> linear_ticks(double lo, double hi, int target = 6) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / target;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
  for (double v = std::ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) {
    t.push_back(std::abs(v) < step * 1e-9 ? 0.0 : v);
  }
  return t;
}

struct Axis {
  double lo = 0, hi = 1;
  bool log = false;
  double map(double v, double a, double b) const {  // to pixel range [a, b]
    const double u = log ? (std::log10(v) - lo) / (hi - lo) : (v - lo) / (hi - lo);
    return a + u * (b - a);
  }
  std::vector<double> ticks() const {
    if (!log) return linear_ticks(lo, hi);
    std::vector<double> t;
    for (double e = std::ceil(lo); e <= hi + 1e-9; e += 1) t.push_back(std::pow(10.0, e));
    return t;
  }
};

bool usable(double v, bool log) {
  return std::isfinite(v) && (!log || v > 0);
}

Axis make_axis(const Panel& p, bool is_x) {
  const bool log = is_x ? p.log_x : p.log_y;
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const Series& s : p.series) {
    const auto& v = is_x ? s.x : s.y;
    for (std::size_t i = 0; i < v.size() && i < s.x.size() && i < s.y.size(); ++i) {
      if (!usable(s.x[i], p.log_x) || !usable(s.y[i], p.log_y)) continue;
      lo = std::min(lo, v[i]);
      hi = std::max(hi, v[i]);
      if (!is_x && i < s.y_lo.size() && usable(s.y_lo[i], p.log_y)) {
        lo = std::min(lo, s.y_lo[i]);
        hi = std::max(hi, s.y_lo[i]);
      }
    }
  }
  Axis a;
  a.log = log;
  if (!std::isfinite(lo)) return a;
  if (log) {
    // The tolerance keeps an exact decade (log10(0.01) = -1.9999999999999996) on its decade.
    lo = std::floor(std::log10(lo) + 1e-9);
    hi = std::ceil(std::log10(hi) - 1e-9);
    if (hi <= lo) hi = lo + 1;
  } else {
    if (hi <= lo) {
      lo -= 0.5;
      hi += 0.5;
    }
    const double pad = is_x ? 0.0 : 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  a.lo = lo;
  a.hi = hi;
  return a;
}

// The labelled points of a panel: a ring at the point, the text to its upper right (to its
// upper left in the right quarter of the plot, so it stays inside); a text that would cover
// one placed before moves down a line until it does not.
void render_labels(std::ostream& o, const Panel& p, const Axis& ax, const Axis& ay, double x0,
                   double x1, double y0, double y1) {
  struct Box {
    double left, right, top, bottom;
  };
  std::vector<Box> placed;
  for (const Label& l : p.labels) {
    if (!usable(l.x, p.log_x) || !usable(l.y, p.log_y)) continue;
    const double px = ax.map(l.x, x0, x1), py = ay.map(l.y, y1, y0);
    const bool left = px > x0 + 0.75 * (x1 - x0);
    const double w = 6.5 * static_cast<double>(l.text.size());
    const double tx = left ? px - 7 : px + 7;
    double ty = py - 7;
    for (bool moved = true; moved;) {
      moved = false;
      const Box b{left ? tx - w : tx, left ? tx : tx + w, ty - 12, ty + 2};
      for (const Box& q : placed) {
        if (b.left < q.right && q.left < b.right && b.top < q.bottom && q.top < b.bottom) {
          ty = q.bottom + 13;
          moved = true;
        }
      }
    }
    placed.push_back({left ? tx - w : tx, left ? tx : tx + w, ty - 12, ty + 2});
    o << "<circle cx=\"" << px << "\" cy=\"" << py << "\" r=\"4\" fill=\"none\" stroke=\""
      << l.color << "\" stroke-width=\"1.5\"/><text x=\"" << tx << "\" y=\"" << ty << "\" fill=\""
      << l.color << "\"" << (left ? " text-anchor=\"end\"" : "") << ">" << esc(l.text)
      << "</text>\n";
  }
}

}  // namespace

std::string render_svg(const std::string& title, const std::vector<Panel>& panels, int columns,
                       int panel_width, int panel_height) {
  const int top = 40, left = 80, right = 20, bottom = 56;
  columns = std::max(1, columns);
  const int rows = (static_cast<int>(panels.size()) + columns - 1) / columns;
  const int width = columns * panel_width;
  const int height = top + rows * (panel_height + bottom);
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << width << "\" height=\"" << height
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n"
    << "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n"
    << "<text x=\"" << width / 2 << "\" y=\"24\" text-anchor=\"middle\" font-size=\"16\">"
    << esc(title) << "</text>\n";
  for (std::size_t pi = 0; pi < panels.size(); ++pi) {
    const Panel& p = panels[pi];
    const int col = static_cast<int>(pi) % columns, row = static_cast<int>(pi) / columns;
    const double x0 = col * panel_width + left, x1 = (col + 1) * panel_width - right;
    const double y0 = top + static_cast<double>(row) * (panel_height + bottom) + 20;
    const double y1 = y0 + panel_height - 20;
    const Axis ax = make_axis(p, true), ay = make_axis(p, false);
    o << "<text x=\"" << x0 << "\" y=\"" << y0 - 6 << "\" font-size=\"13\">" << esc(p.title)
      << "</text>\n";
    o << "<rect x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << x1 - x0 << "\" height=\""
      << y1 - y0 << "\" fill=\"none\" stroke=\"#444\"/>\n";
    for (double t : ax.ticks()) {
      const double px = ax.map(t, x0, x1);
      if (px < x0 - 0.5 || px > x1 + 0.5) continue;
      o << "<line x1=\"" << px << "\" y1=\"" << y0 << "\" x2=\"" << px << "\" y2=\"" << y1
        << "\" stroke=\"#ddd\"/><text x=\"" << px << "\" y=\"" << y1 + 16
        << "\" text-anchor=\"middle\">" << num(t) << "</text>\n";
    }
    for (double t : ay.ticks()) {
      const double py = ay.map(t, y1, y0);
      if (py < y0 - 0.5 || py > y1 + 0.5) continue;
      o << "<line x1=\"" << x0 << "\" y1=\"" << py << "\" x2=\"" << x1 << "\" y2=\"" << py
        << "\" stroke=\"#ddd\"/><text x=\"" << x0 - 6 << "\" y=\"" << py + 4
        << "\" text-anchor=\"end\">" << num(t) << "</text>\n";
    }
    o << "<text x=\"" << (x0 + x1) / 2 << "\" y=\"" << y1 + 34 << "\" text-anchor=\"middle\">"
      << esc(p.x_label) << "</text>\n";
    o << "<text transform=\"translate(" << x0 - 60 << "," << (y0 + y1) / 2
      << ") rotate(-90)\" text-anchor=\"middle\">" << esc(p.y_label) << "</text>\n";
    for (double m : p.markers) {
      if (!usable(m, p.log_x)) continue;
      const double px = ax.map(m, x0, x1);
      o << "<line x1=\"" << px << "\" y1=\"" << y0 << "\" x2=\"" << px << "\" y2=\"" << y1
        << "\" stroke=\"#999\" stroke-dasharray=\"2,3\"/>\n";
    }
    o << "<svg x=\"" << x0 << "\" y=\"" << y0 << "\" width=\"" << x1 - x0 << "\" height=\""
      << y1 - y0 << "\" overflow=\"hidden\">\n";  // clip the lines to the plot area
    for (const Series& s : p.series) {
      if (!s.y_lo.empty()) {
        // A band: along y, back along y_lo, filled half transparent with a thin edge.
        std::ostringstream band;
        band.precision(6);
        const std::size_t n = std::min({s.x.size(), s.y.size(), s.y_lo.size()});
        bool first = true;
        for (std::size_t i = 0; i < n; ++i) {
          if (!usable(s.x[i], p.log_x) || !usable(s.y[i], p.log_y)) continue;
          band << (first ? 'M' : 'L') << ax.map(s.x[i], x0, x1) - x0 << ' '
               << ay.map(s.y[i], y1, y0) - y0 << ' ';
          first = false;
        }
        for (std::size_t i = n; i-- > 0;) {
          if (!usable(s.x[i], p.log_x) || !usable(s.y_lo[i], p.log_y)) continue;
          band << 'L' << ax.map(s.x[i], x0, x1) - x0 << ' ' << ay.map(s.y_lo[i], y1, y0) - y0
               << ' ';
        }
        if (!first) {
          o << "<path d=\"" << band.str() << "Z\" fill=\"" << s.color
            << "\" fill-opacity=\"0.35\" stroke=\"" << s.color << "\" stroke-width=\"0.6\"/>\n";
        }
        continue;
      }
      // Per-pixel-column min and max keep spikes visible in long series.
      const std::size_t n = std::min(s.x.size(), s.y.size());
      const int pixels = static_cast<int>(x1 - x0);
      const bool bucket = n > static_cast<std::size_t>(4 * pixels);
      std::ostringstream path;
      path.precision(6);
      bool pen = false;
      auto point = [&](double px, double py) {
        path << (pen ? 'L' : 'M') << px - x0 << ' ' << py - y0 << ' ';
        pen = true;
      };
      if (bucket) {
        int c = -1;
        double lo = 0, hi = 0;
        auto flush = [&] {
          if (c < 0) return;
          point(x0 + c, ay.map(lo, y1, y0));
          if (hi != lo) point(x0 + c, ay.map(hi, y1, y0));
        };
        for (std::size_t i = 0; i < n; ++i) {
          if (!usable(s.x[i], p.log_x) || !usable(s.y[i], p.log_y)) continue;
          const int ci = static_cast<int>(ax.map(s.x[i], 0, pixels));
          if (ci != c) {
            flush();
            c = ci;
            lo = hi = s.y[i];
          } else {
            lo = std::min(lo, s.y[i]);
            hi = std::max(hi, s.y[i]);
          }
        }
        flush();
      } else {
        for (std::size_t i = 0; i < n; ++i) {
          if (!usable(s.x[i], p.log_x) || !usable(s.y[i], p.log_y)) {
            pen = false;
            continue;
          }
          point(ax.map(s.x[i], x0, x1), ay.map(s.y[i], y1, y0));
        }
      }
      o << "<path d=\"" << path.str() << "\" fill=\"none\" stroke=\"" << s.color
        << "\" stroke-width=\"" << (s.dotted ? "1" : "1.3") << "\""
        << (s.dashed ? " stroke-dasharray=\"6,3\"" : "")
        << (s.dotted ? " stroke-dasharray=\"1,3\"" : "") << "/>\n";
    }
    o << "</svg>\n";
    render_labels(o, p, ax, ay, x0, x1, y0, y1);
    // The legend, top right inside the plot.
    std::size_t longest = 0, labelled = 0;
    for (const Series& s : p.series) {
      longest = std::max(longest, s.label.size());
      labelled += !s.label.empty();
    }
    if (labelled == 0) continue;
    const double lw = 40 + 6.5 * static_cast<double>(longest);
    const double lx = x1 - lw - 6, ly0 = y0 + 6;
    o << "<rect x=\"" << lx << "\" y=\"" << ly0 << "\" width=\"" << lw << "\" height=\""
      << 16 * labelled + 6 << "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#ccc\"/>\n";
    std::size_t row_in_legend = 0;
    for (const Series& s : p.series) {  // series without a label are left out of the legend
      if (s.label.empty()) continue;
      const double ly = ly0 + 16 + 16 * static_cast<double>(row_in_legend++);
      if (!s.y_lo.empty()) {
        o << "<rect x=\"" << lx + 6 << "\" y=\"" << ly - 9
          << "\" width=\"24\" height=\"10\" fill=\"" << s.color
          << "\" fill-opacity=\"0.35\" stroke=\"" << s.color
          << "\" stroke-width=\"0.6\"/><text x=\"" << lx + 36 << "\" y=\"" << ly << "\">"
          << esc(s.label) << "</text>\n";
        continue;
      }
      o << "<line x1=\"" << lx + 6 << "\" y1=\"" << ly - 4 << "\" x2=\"" << lx + 30 << "\" y2=\""
        << ly - 4 << "\" stroke=\"" << s.color << "\" stroke-width=\"2\""
        << (s.dashed ? " stroke-dasharray=\"6,3\"" : "")
        << (s.dotted ? " stroke-dasharray=\"1,3\"" : "") << "/><text x=\"" << lx + 36 << "\" y=\""
        << ly << "\">" << esc(s.label) << "</text>\n";
    }
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace driftflow::plot
