#include "densik/collision.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>

namespace densik {

namespace {

constexpr double kOnLine = 1e-9;
// Beyond this magnitude (in cells) coordinates are far outside any grid; the integer
// shortcuts below are exact within it.
constexpr double kSmall = 1073741824.0;  // 2^30

// floor and ceil without a libm call (baseline x86-64 has no rounding instruction).
inline double Floor(double u) {
  const double t = static_cast<double>(static_cast<int64_t>(u));
  return t > u ? t - 1.0 : t;
}
inline double Ceil(double u) {
  const double t = static_cast<double>(static_cast<int64_t>(u));
  return t < u ? t + 1.0 : t;
}

double SnapToLine(double u) {
  if (!(std::abs(u) < kSmall)) return u;
  const double r = Floor(u + 0.5);
  return std::abs(u - r) < kOnLine ? r : u;
}

bool OnLine(double u) { return u == Floor(u); }

// Calls visit(ix, iy) for every cell with ix in [0, width), iy in [0, height) whose open
// interior the segment (u0, v0)-(u1, v1), in cell units, enters; stops early and returns true
// when visit does. Endpoints must lie within [-1, width + 1] x [-1, height + 1] so that the
// integer conversions below are safe.
template <typename Visit>
bool ForEachEnteredCell(double u0, double v0, double u1, double v1, int width, int height,
                        Visit&& visit) {
  u0 = SnapToLine(u0);
  v0 = SnapToLine(v0);
  u1 = SnapToLine(u1);
  v1 = SnapToLine(v1);
  if (u0 > u1) {
    std::swap(u0, u1);
    std::swap(v0, v1);
  }
  // Rows j whose open interval (j, j + 1) meets the open span (lo, hi), or holds the single
  // value lo when lo == hi.
  auto visit_rows = [&](int i, double lo, double hi) {
    if (lo > hi) std::swap(lo, hi);
    int j_begin, j_end;  // half-open
    if (lo == hi) {
      if (OnLine(lo)) return false;
      j_begin = static_cast<int>(Floor(lo));
      j_end = j_begin + 1;
    } else {
      j_begin = static_cast<int>(Floor(lo));
      j_end = static_cast<int>(Ceil(hi));
    }
    j_begin = std::max(j_begin, 0);
    j_end = std::min(j_end, height);
    for (int j = j_begin; j < j_end; ++j) {
      if (visit(i, j)) return true;
    }
    return false;
  };

  if (u0 == u1) {
    if (OnLine(u0)) return false;  // along a vertical grid line: only edges are touched
    const int i = static_cast<int>(Floor(u0));
    if (i < 0 || i >= width) return false;
    return visit_rows(i, v0, v1);
  }
  const double slope = (v1 - v0) / (u1 - u0);
  const int i_begin = std::max(static_cast<int>(Floor(u0)), 0);
  const int i_end = std::min(static_cast<int>(Ceil(u1)), width);
  for (int i = i_begin; i < i_end; ++i) {
    const double ua = std::max(u0, static_cast<double>(i));
    const double ub = std::min(u1, static_cast<double>(i + 1));
    if (!(ua < ub)) continue;
    const double va = ua == u0 ? v0 : SnapToLine(v0 + (ua - u0) * slope);
    const double vb = ub == u1 ? v1 : SnapToLine(v0 + (ub - u0) * slope);
    if (visit_rows(i, va, vb)) return true;
  }
  return false;
}

struct GridSegment {
  double u0, v0, u1, v1;
  bool inside_box;  // both endpoints within the closed grid rectangle
};

// A world point in cell units of a rotated grid: R(-yaw) (p - origin) / resolution.
template <typename Real>
void RotatedToGrid(const OccupancyGrid& grid, Real x, Real y, Real* u, Real* v) {
  const Real inv = Real{1} / grid.resolution();
  const Real dx = x - grid.origin().x(), dy = y - grid.origin().y();
  const Real c = grid.cos_yaw(), s = grid.sin_yaw();
  *u = (c * dx + s * dy) * inv;
  *v = (c * dy - s * dx) * inv;
}

GridSegment ToGrid(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  GridSegment s{0, 0, 0, 0, false};
  if (grid.yaw() == 0.0) {
    const double inv = 1.0 / grid.resolution();
    s = {SnapToLine((a.x() - grid.origin().x()) * inv),
         SnapToLine((a.y() - grid.origin().y()) * inv),
         SnapToLine((b.x() - grid.origin().x()) * inv),
         SnapToLine((b.y() - grid.origin().y()) * inv), false};
  } else {
    RotatedToGrid(grid, a.x(), a.y(), &s.u0, &s.v0);
    RotatedToGrid(grid, b.x(), b.y(), &s.u1, &s.v1);
    s = {SnapToLine(s.u0), SnapToLine(s.v0), SnapToLine(s.u1), SnapToLine(s.v1), false};
  }
  auto in = [&](double u, double v) {
    return u >= 0.0 && v >= 0.0 && u <= grid.width() && v <= grid.height();
  };
  s.inside_box = in(s.u0, s.v0) && in(s.u1, s.v1);
  return s;
}

bool Finite(const GridSegment& s) {
  return std::isfinite(s.u0) && std::isfinite(s.v0) && std::isfinite(s.u1) && std::isfinite(s.v1);
}

// Clips the segment (u0, v0)-(u1, v1), in cell units, to the closed grid rectangle
// [0, width] x [0, height]. Returns false when nothing remains; cells outside the grid are free
// here, so the clipped part is all that can enter an occupied cell. One axis at a time, each cut
// point computed from the line's slope at a coordinate on the grid, so that a segment of 1e310
// cells still gives the few cells of a small grid that it crosses (a parametric clip would lose
// them in the rounding of its parameter). Real is double for coordinates of moderate size and
// long double (x86-64's 80-bit format) for a segment whose end is so far from the grid that its
// arithmetic would overflow a double: fuzzing found an origin near 1e308 against an arm near
// (0, 0), where the clip computed inf - inf = NaN.
template <typename Real>
bool ClipToGrid(Real u0, Real v0, Real u1, Real v1, const OccupancyGrid& grid, GridSegment* out) {
  const Real w = grid.width(), h = grid.height();
  // Clips (x0, y0)-(x1, y1) to x in [0, limit], y following the line.
  auto clip_axis = [](Real& x0, Real& y0, Real& x1, Real& y1, Real limit) {
    if (x0 > x1) {
      std::swap(x0, x1);
      std::swap(y0, y1);
    }
    if (x1 < 0 || x0 > limit) return false;
    if (x0 == x1) return true;
    const Real slope = (y1 - y0) / (x1 - x0);
    if (x0 < 0) {
      y0 = y0 + (0 - x0) * slope;
      x0 = 0;
    }
    if (x1 > limit) {
      y1 = y1 - (x1 - limit) * slope;
      x1 = limit;
    }
    return true;
  };
  if (!clip_axis(u0, v0, u1, v1, w) || !clip_axis(v0, u0, v1, u1, h)) return false;
  const auto on_grid = [](Real x, Real limit) {
    return static_cast<double>(std::clamp(x, Real{0}, limit));
  };
  *out = {SnapToLine(on_grid(u0, w)), SnapToLine(on_grid(v0, h)), SnapToLine(on_grid(u1, w)),
          SnapToLine(on_grid(v1, h)), true};
  return Finite(*out);
}

// Grid coordinates up to this magnitude (in cells) clip in double: their differences and the
// products of the clip stay far below the double range.
constexpr double kDoubleClipLimit = 1e150;

// The part of the segment a-b (world frame), `s` in cell units (ToGrid), within the closed grid
// rectangle.
bool OnGrid(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
            const GridSegment& s, GridSegment* out) {
  if (s.inside_box) {
    *out = s;
    return true;
  }
  if (std::max({std::abs(s.u0), std::abs(s.v0), std::abs(s.u1), std::abs(s.v1)}) <=
      kDoubleClipLimit) {
    return ClipToGrid(s.u0, s.v0, s.u1, s.v1, grid, out);
  }
  using Real = long double;
  if (grid.yaw() != 0.0) {
    Real u0, v0, u1, v1;
    RotatedToGrid<Real>(grid, a.x(), a.y(), &u0, &v0);
    RotatedToGrid<Real>(grid, b.x(), b.y(), &u1, &v1);
    return ClipToGrid(u0, v0, u1, v1, grid, out);
  }
  const Real inv = Real{1} / grid.resolution();
  return ClipToGrid(
      (Real{a.x()} - grid.origin().x()) * inv, (Real{a.y()} - grid.origin().y()) * inv,
      (Real{b.x()} - grid.origin().x()) * inv, (Real{b.y()} - grid.origin().y()) * inv, grid, out);
}

// `s` is the segment a-b in cell units (ToGrid).
template <typename Visit>
bool VisitGridCells(const OccupancyGrid& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                    const GridSegment& s, Visit&& visit) {
  if (!a.allFinite() || !b.allFinite()) return false;
  GridSegment on;
  if (!OnGrid(grid, a, b, s, &on)) return false;
  return ForEachEnteredCell(on.u0, on.v0, on.u1, on.v1, grid.width(), grid.height(), visit);
}

}  // namespace

std::vector<Eigen::Vector2i> SegmentCells(const OccupancyGrid& grid, const Eigen::Vector2d& a,
                                          const Eigen::Vector2d& b) {
  std::vector<Eigen::Vector2i> cells;
  VisitGridCells(grid, a, b, ToGrid(grid, a, b), [&](int ix, int iy) {
    cells.emplace_back(ix, iy);
    return false;
  });
  return cells;
}

bool SegmentCollides(const OccupancyGrid& grid, const Eigen::Vector2d& a,
                     const Eigen::Vector2d& b) {
  const GridSegment s = ToGrid(grid, a, b);
  if (grid.outside_occupied() && !s.inside_box) {
    // Part of the segment lies strictly outside the closed grid rectangle, in occupied space.
    // (A segment running along the rectangle's boundary stays inside the closed rectangle and
    // only touches the outside cells' edges: it is traced like any other.)
    return true;
  }
  return VisitGridCells(grid, a, b, s, [&](int ix, int iy) { return grid.Occupied(ix, iy); });
}

bool BodyCollides(const OccupancyGrid& grid, const Pose2& frame,
                  std::span<const Eigen::Vector2d> body) {
  if (body.empty()) return false;
  if (body.size() == 1) {
    const Eigen::Vector2d p = frame * body[0];
    return SegmentCollides(grid, p, p);
  }
  Eigen::Vector2d previous = frame * body[0];
  for (size_t k = 1; k < body.size(); ++k) {
    const Eigen::Vector2d next = frame * body[k];
    if (SegmentCollides(grid, previous, next)) return true;
    previous = next;
  }
  return false;
}

int FirstCollidingModule(const OccupancyGrid& grid, const Manipulator& manipulator,
                         std::span<const int> states) {
  if (!manipulator.ValidStates(states)) {
    throw std::invalid_argument("collision check: invalid states");
  }
  Pose2 frame = manipulator.base();
  for (int i = 0; i < manipulator.num_modules(); ++i) {
    const ModuleState& state =
        manipulator.module(i).states[static_cast<size_t>(states[static_cast<size_t>(i)])];
    if (BodyCollides(grid, frame, state.body)) return i;
    frame = frame * state.transform;
  }
  return -1;
}

}  // namespace densik
