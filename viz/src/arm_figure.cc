#include "densik/viz/arm_figure.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include "densik/viz/svg_document.h"

namespace densik::viz {

namespace {

// World bounds of everything drawn.
struct Bounds {
  double x0 = std::numeric_limits<double>::infinity(), y0 = x0, x1 = -x0, y1 = -x0;
  void Extend(double x, double y) {
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
};

Bounds FigureBounds(const ArmFigure& figure) {
  Bounds b;
  b.Extend(figure.base.x(), figure.base.y());
  for (const DrawnArm& arm : figure.arms) {
    b.Extend(arm.target.x(), arm.target.y());
    for (const Pose2& f : arm.frames) b.Extend(f.x(), f.y());
  }
  if (const OccupancyGrid* g = figure.grid; g != nullptr && g->width() > 0) {
    // The four corners of a grid whose axes may be rotated.
    const double c = g->cos_yaw(), s = g->sin_yaw();
    for (double u : {0.0, g->resolution() * g->width()}) {
      for (double v : {0.0, g->resolution() * g->height()}) {
        b.Extend(g->origin().x() + c * u - s * v, g->origin().y() + s * u + c * v);
      }
    }
  }
  b.x0 -= 1.0;
  b.y0 -= 1.0;
  b.x1 += 1.0;
  b.y1 += 1.0;
  return b;
}

// Occupied cells, one rectangle per horizontal run (crisp edges, small files).
void DrawGrid(SvgDocument& svg, const OccupancyGrid& grid) {
  std::string attributes = "fill=\"#555\" shape-rendering=\"crispEdges\"";
  if (grid.yaw() != 0.0) {
    // Cells drawn in the grid's frame, turned about its origin (world y up: counter-clockwise).
    attributes += " transform=\"rotate(" + Number(grid.yaw() * 180.0 / std::numbers::pi) + " " +
                  Number(grid.origin().x()) + " " + Number(grid.origin().y()) + ")\"";
  }
  svg.BeginGroup(attributes);
  const double r = grid.resolution();
  for (int iy = 0; iy < grid.height(); ++iy) {
    for (int ix = 0; ix < grid.width();) {
      if (!grid.Occupied(ix, iy)) {
        ++ix;
        continue;
      }
      int end = ix;
      while (end < grid.width() && grid.Occupied(end, iy)) ++end;
      svg.Rect(grid.origin().x() + ix * r, grid.origin().y() + iy * r, (end - ix) * r, r);
      ix = end;
    }
  }
  svg.EndGroup();
}

void DrawArm(SvgDocument& svg, const Pose2& base, const DrawnArm& arm, double stroke) {
  std::vector<Point> chain{{base.x(), base.y()}};
  for (const Pose2& f : arm.frames) chain.push_back({f.x(), f.y()});
  const std::string colour = "\"" + arm.colour + "\"";
  svg.Polyline(chain, "stroke-linejoin=\"round\" stroke=" + colour + " stroke-width=\"" +
                          Number(stroke) + "\"");
  for (const Pose2& f : arm.frames) svg.Circle({f.x(), f.y()}, 1.5 * stroke, "fill=" + colour);
  // The target: a ring with its heading.
  const Pose2& t = arm.target;
  const std::string target_stroke = "stroke=" + colour + " stroke-width=\"" + Number(stroke) + "\"";
  svg.Circle({t.x(), t.y()}, 0.2, "fill=\"none\" " + target_stroke);
  svg.Line({t.x(), t.y()}, {t.x() + 0.6 * t.cos_theta(), t.y() + 0.6 * t.sin_theta()},
           target_stroke);
}

}  // namespace

std::string ArmFigureSvg(const ArmFigure& figure) {
  const Bounds b = FigureBounds(figure);
  const double scale = 800.0 / std::max(b.x1 - b.x0, b.y1 - b.y0);  // pixels per length unit
  const double caption_h = 24.0 / scale;
  const double w = b.x1 - b.x0, h = b.y1 - b.y0 + caption_h;
  SvgDocument svg(w * scale, h * scale,
                  Number(b.x0) + " " + Number(-b.y1) + " " + Number(w) + " " + Number(h));
  svg.Rect(b.x0, -b.y1, w, h, "fill=\"white\"");
  // Flip y so that world coordinates can be written directly.
  svg.BeginGroup("transform=\"scale(1,-1)\"");
  if (figure.grid != nullptr) DrawGrid(svg, *figure.grid);
  const double stroke = 3.0 / scale;
  for (const DrawnArm& arm : figure.arms) DrawArm(svg, figure.base, arm, stroke);
  svg.Rect(figure.base.x() - 3 * stroke, figure.base.y() - 3 * stroke, 6 * stroke, 6 * stroke,
           "fill=\"black\"");
  svg.EndGroup();
  svg.Text({b.x0 + 4.0 / scale, -b.y0 + 17.0 / scale}, figure.caption,
           "font-family=\"sans-serif\" font-size=\"" + Number(14.0 / scale) + "\"");
  return svg.Finish();
}

}  // namespace densik::viz
