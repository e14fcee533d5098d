#include "densik/viz/latency_plot.h"

#include <algorithm>
#include <cmath>

#include "densik/viz/svg_document.h"

namespace densik::viz {

namespace {

constexpr double kWidth = 720, kHeight = 420, kLeft = 70, kRight = 20, kTop = 40, kBottom = 60;
constexpr int kMinDecades = 3;  // to 99.9 %

// Position of a percentile on the log axis: log10(1 / (1 - p)), 0 for 0 %, 2 for 99 %.
double Decades(double percentile) { return -std::log10(1.0 - percentile / 100.0); }

// A round step for about five gridlines up to `top`.
double Step(double top) {
  const double raw = top / 5.0;
  const double decade = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0}) {
    if (raw <= m * decade) return m * decade;
  }
  return 10.0 * decade;
}

struct Axes {
  int decades;
  double y_max;
  double X(double percentile) const {
    return kLeft + Decades(percentile) / decades * (kWidth - kLeft - kRight);
  }
  double Y(double us) const { return kHeight - kBottom - us / y_max * (kHeight - kTop - kBottom); }
};

Axes AxesOf(std::span<const LatencyCurve> curves) {
  double deepest = 0.0, highest = 0.0;
  for (const LatencyCurve& c : curves) {
    for (const PercentilePoint& p : c.points) {
      deepest = std::max(deepest, Decades(p.percentile));
      highest = std::max(highest, p.value_us);
    }
  }
  const double step = Step(std::max(highest, 1.0));
  return {std::max(kMinDecades, static_cast<int>(std::ceil(deepest - 1e-9))),
          std::ceil(std::max(highest, 1.0) / step) * step};
}

void DrawAxes(SvgDocument& svg, const Axes& a) {
  for (int d = 0; d <= a.decades; ++d) {
    const double percentile = 100.0 * (1.0 - std::pow(10.0, -d));
    const double x = a.X(percentile);
    svg.Line({x, kTop}, {x, kHeight - kBottom}, "stroke=\"#ddd\"");
    svg.Text({x, kHeight - kBottom + 16}, PercentileLabel(percentile), "text-anchor=\"middle\"");
  }
  const double step = Step(a.y_max);
  for (double us = 0.0; us <= a.y_max + 1e-9; us += step) {
    const double y = a.Y(us);
    svg.Line({kLeft, y}, {kWidth - kRight, y}, "stroke=\"#ddd\"");
    svg.Text({kLeft - 6, y + 4}, Number(us, 1), "text-anchor=\"end\"");
  }
  svg.Text({kLeft + (kWidth - kLeft - kRight) / 2, kHeight - 24},
           "percentile (log scale of 1/(1-p))", "text-anchor=\"middle\"");
  svg.Text({16, kTop + (kHeight - kTop - kBottom) / 2}, "latency (us)",
           "text-anchor=\"middle\" transform=\"rotate(-90 16 " +
               Number(kTop + (kHeight - kTop - kBottom) / 2) + ")\"");
}

void DrawCurve(SvgDocument& svg, const Axes& a, const LatencyCurve& curve, size_t index) {
  const std::string colour = "\"" + SeriesColour(index) + "\"";
  std::vector<Point> line;
  for (const PercentilePoint& p : curve.points)
    line.push_back({a.X(p.percentile), a.Y(p.value_us)});
  svg.Polyline(line, "class=\"curve\" stroke=" + colour + " stroke-width=\"2\"");
  for (const PercentilePoint& m : curve.marks) {
    std::string tooltip = "p";
    tooltip.append(Number(m.percentile, 3)).append(" ").append(Number(m.value_us, 1)).append(" us");
    svg.Circle({a.X(m.percentile), a.Y(m.value_us)}, 4, "fill=" + colour, tooltip);
  }
  svg.Text({kLeft + 10, kTop + 16 + 16 * static_cast<double>(index)}, curve.label,
           "fill=" + colour);
}

}  // namespace

std::string PercentileLabel(double percentile) { return Number(percentile, 6) + "%"; }

std::string LatencyPercentilePlotSvg(std::span<const LatencyCurve> curves,
                                     const std::string& title) {
  const Axes a = AxesOf(curves);
  SvgDocument svg(kWidth, kHeight, "", "font-family=\"sans-serif\" font-size=\"12\"");
  svg.Rect(0, 0, kWidth, kHeight, "fill=\"white\"");
  svg.Text({kLeft, 22}, title, "font-size=\"14\"");
  DrawAxes(svg, a);
  for (size_t k = 0; k < curves.size(); ++k) DrawCurve(svg, a, curves[k], k);
  return svg.Finish();
}

}  // namespace densik::viz
