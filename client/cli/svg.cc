#include "svg.h"

#include <algorithm>
#include <cstdio>
#include <limits>

namespace densik::tools {

namespace {

std::string Format(const char* format, double a, double b, double c, double d) {
  char text[256];
  std::snprintf(text, sizeof(text), format, a, b, c, d);
  return text;
}

}  // namespace

std::string ArmSvg(const OccupancyGrid* grid, const Pose2& base, std::span<const Pose2> frames,
                   const Pose2& target, bool collision_free, const std::string& caption) {
  // World bounds of everything drawn, with a margin of one length unit.
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  auto extend = [&](double x, double y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  };
  extend(base.x(), base.y());
  extend(target.x(), target.y());
  for (const Pose2& f : frames) extend(f.x(), f.y());
  if (grid != nullptr && grid->width() > 0) {
    extend(grid->origin().x(), grid->origin().y());
    extend(grid->origin().x() + grid->resolution() * grid->width(),
           grid->origin().y() + grid->resolution() * grid->height());
  }
  x0 -= 1.0;
  y0 -= 1.0;
  x1 += 1.0;
  y1 += 1.0;
  const double scale = 800.0 / std::max(x1 - x0, y1 - y0);  // pixels per length unit

  std::string svg = Format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
      "viewBox=\"%.4f %.4f ",
      (x1 - x0) * scale, (y1 - y0) * scale + 24.0, x0, -y1);
  svg += Format("%.4f %.4f\">\n", x1 - x0, y1 - y0 + 24.0 / scale, 0, 0);
  svg += Format("<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\" fill=\"white\"/>\n", x0,
                -y1, x1 - x0, y1 - y0 + 24.0 / scale);
  // Flip y so that world coordinates can be written directly.
  svg += "<g transform=\"scale(1,-1)\">\n";
  if (grid != nullptr) {
    // Occupied cells, one rectangle per horizontal run (crisp edges, small files).
    svg += "<g fill=\"#555\" shape-rendering=\"crispEdges\">\n";
    const double r = grid->resolution();
    for (int iy = 0; iy < grid->height(); ++iy) {
      for (int ix = 0; ix < grid->width();) {
        if (!grid->Occupied(ix, iy)) {
          ++ix;
          continue;
        }
        int end = ix;
        while (end < grid->width() && grid->Occupied(end, iy)) ++end;
        svg += Format("<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\"/>\n",
                      grid->origin().x() + ix * r, grid->origin().y() + iy * r, (end - ix) * r, r);
        ix = end;
      }
    }
    svg += "</g>\n";
  }
  const double stroke = 3.0 / scale;
  // The chain.
  svg += "<polyline fill=\"none\" stroke-linejoin=\"round\" stroke=\"";
  svg += collision_free ? "#1f77b4" : "#d62728";
  svg += Format("\" stroke-width=\"%.4f\" points=\"%.4f,%.4f", stroke, base.x(), base.y(), 0);
  for (const Pose2& f : frames) svg += Format(" %.4f,%.4f", f.x(), f.y(), 0, 0);
  svg += "\"/>\n";
  for (const Pose2& f : frames) {
    svg += Format("<circle cx=\"%.4f\" cy=\"%.4f\" r=\"%.4f\" fill=\"#1f77b4\"/>\n", f.x(), f.y(),
                  1.5 * stroke, 0);
  }
  svg += Format("<rect x=\"%.4f\" y=\"%.4f\" width=\"%.4f\" height=\"%.4f\" fill=\"black\"/>\n",
                base.x() - 3 * stroke, base.y() - 3 * stroke, 6 * stroke, 6 * stroke);
  // The target: a ring with its heading.
  svg += Format(
      "<circle cx=\"%.4f\" cy=\"%.4f\" r=\"%.4f\" fill=\"none\" stroke=\"#2ca02c\" "
      "stroke-width=\"%.4f\"/>\n",
      target.x(), target.y(), 0.2, stroke);
  svg += Format("<line x1=\"%.4f\" y1=\"%.4f\" x2=\"%.4f\" y2=\"%.4f\" stroke=\"#2ca02c\" ",
                target.x(), target.y(), target.x() + 0.6 * target.cos_theta(),
                target.y() + 0.6 * target.sin_theta());
  svg += Format("stroke-width=\"%.4f\"/>\n", stroke, 0, 0, 0);
  svg += "</g>\n";
  std::string escaped;
  for (char c : caption) {
    if (c == '<') {
      escaped += "&lt;";
    } else if (c == '&') {
      escaped += "&amp;";
    } else {
      escaped += c;
    }
  }
  svg += Format("<text x=\"%.4f\" y=\"%.4f\" font-family=\"sans-serif\" font-size=\"%.4f\">",
                x0 + 4.0 / scale, -y0 + 17.0 / scale, 14.0 / scale, 0);
  svg += escaped + "</text>\n</svg>\n";
  return svg;
}

}  // namespace densik::tools
