#include "densik/viz/tradeoff_plot.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "densik/viz/svg_document.h"

namespace densik::viz {

namespace {

constexpr double kWidth = 760, kHeight = 420, kLeft = 70, kRight = 150, kTop = 40, kBottom = 50;

// The axes: decades of microseconds across, convergence in steps of 5 % up.
struct Axes {
  double x0, x1;      // log10 of the first and last decade
  double y_lo, y_hi;  // percent
  double X(double us) const {
    return kLeft + (std::log10(std::max(us, 0.1)) - x0) / std::max(x1 - x0, 1.0) *
                       (kWidth - kLeft - kRight);
  }
  double Y(double pct) const {
    return kTop + (y_hi - pct) / std::max(y_hi - y_lo, 1.0) * (kHeight - kTop - kBottom);
  }
};

Axes AxesOf(std::span<const TradeoffPoint> points) {
  double lo = 1e9, hi = 1e-9, y_lo = 100.0, y_hi = 0.0;
  for (const TradeoffPoint& p : points) {
    lo = std::min(lo, std::max(p.median_us, 0.1));
    hi = std::max(hi, std::max(p.p99_us, p.median_us));
    y_lo = std::min(y_lo, p.converged_pct);
    y_hi = std::max(y_hi, p.converged_pct);
  }
  return {std::floor(std::log10(lo)), std::ceil(std::log10(hi)), std::floor(y_lo / 10.0) * 10.0,
          std::min(100.0, std::ceil(y_hi / 10.0) * 10.0 + 5.0)};
}

std::string DecadeLabel(double e) {
  return e < 3 ? std::to_string(static_cast<int>(std::pow(10.0, e))) + " us"
               : std::to_string(static_cast<int>(std::pow(10.0, e - 3))) + " ms";
}

void DrawGridLines(SvgDocument& svg, const Axes& a, const std::string& tolerance) {
  for (double e = a.x0; e <= a.x1; e += 1.0) {
    const double x = a.X(std::pow(10.0, e));
    svg.Line({x, kTop}, {x, kHeight - kBottom}, "stroke=\"#ddd\"");
    svg.Text({x - 14, kHeight - kBottom + 16}, DecadeLabel(e));
  }
  for (double pct = a.y_lo; pct <= a.y_hi + 1e-9; pct += 5.0) {
    const double y = a.Y(pct);
    svg.Line({kLeft, y}, {kWidth - kRight, y}, "stroke=\"#ddd\"");
    svg.Text({kLeft - 40, y + 4}, Number(pct) + "%");
  }
  svg.Text({kLeft + 150, kHeight - 12}, "time per query: median (dot) to p99 (whisker), log scale");
  svg.Text({14, kTop + 150}, "converged at tolerance " + tolerance,
           "transform=\"rotate(-90 14 " + Number(kTop + 150) + ")\"");
}

// Labels right of the whisker, moved down until they overlap no label placed before.
class LabelPlacer {
 public:
  double Place(double x, double width, double y) {
    for (bool moved = true; moved;) {
      moved = false;
      for (const Box& b : placed_) {
        // Only a move down counts: in floating point (b.y + 13) - b.y can round below 13, and
        // a label already at b.y + 13 would then be "moved" onto itself forever.
        if (x < b.x1 && b.x0 < x + width && std::abs(y - b.y) < 13 && b.y + 13 > y) {
          y = b.y + 13;
          moved = true;
        }
      }
    }
    placed_.push_back({x, x + width, y});
    return y;
  }

 private:
  struct Box {
    double x0, x1, y;
  };
  std::vector<Box> placed_;
};

}  // namespace

std::string TradeoffPlotSvg(std::span<const TradeoffPoint> points, const std::string& title,
                            const std::string& tolerance) {
  const Axes a = AxesOf(points);
  SvgDocument svg(kWidth, kHeight, "", "font-family=\"sans-serif\" font-size=\"12\"");
  svg.Rect(0, 0, kWidth, kHeight, "fill=\"white\"");
  svg.Text({kLeft, 22}, title, "font-size=\"14\"");
  DrawGridLines(svg, a, tolerance);
  LabelPlacer labels;
  for (size_t k = 0; k < points.size(); ++k) {
    const TradeoffPoint& p = points[k];
    const std::string colour = "\"" + SeriesColour(k) + "\"";
    const double x = a.X(p.median_us), x99 = a.X(p.p99_us), y = a.Y(p.converged_pct);
    const double label_y =
        labels.Place(x99 + 6, 7.0 * static_cast<double>(p.name.size() + 7), y + 4);
    svg.Line({x, y}, {x99, y}, "stroke=" + colour + " stroke-width=\"2\"");
    svg.Line({x99, y - 5}, {x99, y + 5}, "stroke=" + colour + " stroke-width=\"2\"");
    svg.Circle({x, y}, 5, "fill=" + colour);
    svg.Text({x99 + 6, label_y},
             p.name + " " + Number(std::round(p.converged_pct * 10.0) / 10.0) + "%",
             "fill=" + colour);
  }
  return svg.Finish();
}

}  // namespace densik::viz
