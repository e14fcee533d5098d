#include "densik/sectors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "densik/collision.h"

namespace densik {

namespace {

int ArmCells(double arm, double resolution) {
  if (!(arm >= 0.0) || !std::isfinite(arm)) {
    throw std::invalid_argument("sector spec: arms must be non-negative and finite");
  }
  return std::max(1, static_cast<int>(std::lround(arm / resolution)));
}

// Points along a polyline at the midpoints of pieces one map cell long (at least one piece).
std::vector<Eigen::Vector2d> SampleBody(const std::vector<Eigen::Vector2d>& body,
                                        double resolution) {
  if (body.size() <= 1) return body;
  double length = 0.0;
  for (size_t k = 1; k < body.size(); ++k) length += (body[k] - body[k - 1]).norm();
  if (length == 0.0) return {body.front()};
  const int pieces = std::max(1, static_cast<int>(std::ceil(length / resolution - 1e-9)));
  std::vector<Eigen::Vector2d> samples;
  samples.reserve(static_cast<size_t>(pieces));
  size_t segment = 1;
  double segment_start = 0.0;  // arc length at body[segment - 1]
  for (int k = 0; k < pieces; ++k) {
    const double s = (k + 0.5) * length / pieces;
    while (segment + 1 < body.size() &&
           segment_start + (body[segment] - body[segment - 1]).norm() < s) {
      segment_start += (body[segment] - body[segment - 1]).norm();
      ++segment;
    }
    const Eigen::Vector2d d = body[segment] - body[segment - 1];
    const double len = d.norm();
    const double t = len > 0.0 ? std::clamp((s - segment_start) / len, 0.0, 1.0) : 0.0;
    samples.push_back(body[segment - 1] + t * d);
  }
  return samples;
}

}  // namespace

ObstacleField::ObstacleField(const Manipulator& manipulator, OccupancyGrid grid,
                             const SectorSpec& spec)
    : grid_(std::move(grid)),
      b_arm_cells_(ArmCells(spec.b_arm, grid_.resolution())),
      c_arm_cells_(ArmCells(spec.c_arm, grid_.resolution())) {
  occupied_ = MakeCountGrid(0);
  cross_b_ = MakeCountGrid(b_arm_cells_);
  cross_c_ = MakeCountGrid(c_arm_cells_);
  MakeClearance();

  const double inv = 1.0 / grid_.resolution();
  // The bounding circle of the points' queried cells: a cross arm of `arm` cells, plus one
  // cell of rounding between a point and the cell it falls in.
  auto scaled = [inv](const std::vector<Eigen::Vector2d>& pts, int arm) {
    ScaledPoints out;
    if (pts.empty()) return out;
    Eigen::Vector2d lo = pts.front(), hi = pts.front();
    for (const Eigen::Vector2d& p : pts) {
      out.x.push_back(p.x() * inv);
      out.y.push_back(p.y() * inv);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    out.centre = 0.5 * (lo + hi);
    for (const Eigen::Vector2d& p : pts) {
      out.radius_cells = std::max(out.radius_cells, (p - out.centre).norm() * inv);
    }
    out.radius_cells += arm + 1;
    return out;
  };

  const int p = manipulator.num_modules();
  states_.resize(static_cast<size_t>(p));
  for (int i = 0; i < p; ++i) {
    for (const ModuleState& state : manipulator.module(i).states) {
      StateData data;
      data.body = state.body;
      data.points.a = SampleBody(state.body, grid_.resolution());
      if (i + 1 < p) {
        for (const ModuleState& next : manipulator.module(i + 1).states) {
          const Pose2 end1 = state.transform * next.transform;
          data.points.b.push_back(end1.translation());
          if (i + 2 < p) {
            // Module i + 2 in the same state as module i + 1: the points span the arc two
            // module lengths ahead without the 25-fold cost of every state pair.
            const auto& after = manipulator.module(i + 2).states;
            const size_t same = std::min(data.points.b.size() - 1, after.size() - 1);
            data.points.c.push_back((end1 * after[same].transform).translation());
          }
        }
      }
      data.a = scaled(data.points.a, 0);
      data.b = scaled(data.points.b, b_arm_cells_);
      data.c = scaled(data.points.c, c_arm_cells_);
      if (!state.body.empty()) {
        Eigen::Vector2d lo = state.body.front(), hi = state.body.front();
        for (const Eigen::Vector2d& q : state.body) {
          lo = lo.cwiseMin(q);
          hi = hi.cwiseMax(q);
        }
        data.body_centre = 0.5 * (lo + hi);
        for (const Eigen::Vector2d& q : state.body) {
          data.body_radius_cells = std::max(data.body_radius_cells, (q - data.body_centre).norm());
        }
        data.body_radius_cells *= inv;
      }
      states_[static_cast<size_t>(i)].push_back(std::move(data));
    }
  }
}

ObstacleField::CountGrid ObstacleField::MakeCountGrid(int pad) const {
  CountGrid g;
  g.pad = pad;
  g.padded_width = grid_.width() + 2 * pad;
  g.padded_height = grid_.height() + 2 * pad;
  g.outside = grid_.outside_occupied() ? static_cast<uint16_t>(4 * pad + 1) : 0;
  g.counts.resize(static_cast<size_t>(g.padded_width) * static_cast<size_t>(g.padded_height));
  for (int py = 0; py < g.padded_height; ++py) {
    for (int px = 0; px < g.padded_width; ++px) {
      const int ix = px - pad, iy = py - pad;
      int count = grid_.Occupied(ix, iy) ? 1 : 0;
      for (int d = 1; d <= pad; ++d) {
        count += grid_.Occupied(ix - d, iy) + grid_.Occupied(ix + d, iy) +
                 grid_.Occupied(ix, iy - d) + grid_.Occupied(ix, iy + d);
      }
      g.counts[static_cast<size_t>(py) * g.padded_width + px] = static_cast<uint16_t>(count);
    }
  }
  return g;
}

void ObstacleField::MakeClearance() {
  const int w = grid_.width(), h = grid_.height();
  constexpr int kFar = std::numeric_limits<uint16_t>::max();
  std::vector<int> d(static_cast<size_t>(w) * static_cast<size_t>(h), kFar);
  auto at = [&](int x, int y) -> int& { return d[static_cast<size_t>(y) * w + x]; };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (grid_.Occupied(x, y)) {
        at(x, y) = 0;
      } else if (grid_.outside_occupied()) {
        at(x, y) = std::min({x + 1, y + 1, w - x, h - y});
      }
    }
  }
  // Two chamfer passes over the 8-neighbourhood with unit steps: the exact Chebyshev distance.
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int& v = at(x, y);
      if (x > 0) v = std::min(v, at(x - 1, y) + 1);
      if (y > 0) {
        v = std::min(v, at(x, y - 1) + 1);
        if (x > 0) v = std::min(v, at(x - 1, y - 1) + 1);
        if (x + 1 < w) v = std::min(v, at(x + 1, y - 1) + 1);
      }
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    for (int x = w - 1; x >= 0; --x) {
      int& v = at(x, y);
      if (x + 1 < w) v = std::min(v, at(x + 1, y) + 1);
      if (y + 1 < h) {
        v = std::min(v, at(x, y + 1) + 1);
        if (x + 1 < w) v = std::min(v, at(x + 1, y + 1) + 1);
        if (x > 0) v = std::min(v, at(x - 1, y + 1) + 1);
      }
    }
  }
  clearance_.resize(d.size());
  for (size_t k = 0; k < d.size(); ++k) clearance_[k] = static_cast<uint16_t>(std::min(d[k], kFar));
}

bool ObstacleField::Clear(const Eigen::Vector2d& centre, double radius_cells) const {
  const double inv = 1.0 / grid_.resolution();
  const double u = (centre.x() - grid_.origin().x()) * inv;
  const double v = (centre.y() - grid_.origin().y()) * inv;
  if (!(u >= 0.0 && v >= 0.0 && u < grid_.width() && v < grid_.height())) return false;
  // A point within radius r (Euclidean, hence Chebyshev) of a point of cell c is in a cell at
  // Chebyshev distance at most r + 1 from c; an occupied cell farther than that is out of reach.
  const int d = clearance_[static_cast<size_t>(v) * static_cast<size_t>(grid_.width()) +
                           static_cast<size_t>(u)];
  return d > radius_cells + 1.0;
}

int ObstacleField::SumAt(const CountGrid& g, const ScaledPoints& points, const Pose2& frame) const {
  if (points.x.empty() || Clear(frame * points.centre, points.radius_cells)) return 0;
  const double inv = 1.0 / grid_.resolution();
  const double fu = (frame.x() - grid_.origin().x()) * inv + g.pad;
  const double fv = (frame.y() - grid_.origin().y()) * inv + g.pad;
  const double c = frame.cos_theta(), s = frame.sin_theta();
  const double width = g.padded_width, height = g.padded_height;
  const size_t n = points.x.size();
  const double* px = points.x.data();
  const double* py = points.y.data();
  int sum = 0;
  for (size_t k = 0; k < n; ++k) {
    const double u = fu + c * px[k] - s * py[k];
    const double v = fv + s * px[k] + c * py[k];
    if (u >= 0.0 && v >= 0.0 && u < width && v < height) {
      sum += g.counts[static_cast<size_t>(static_cast<int>(v)) * g.padded_width +
                      static_cast<size_t>(static_cast<int>(u))];
    } else {
      sum += g.outside;
    }
  }
  return sum;
}

SectorCounts ObstacleField::Count(int module, int state, const Pose2& frame,
                                  Avoidance avoidance) const {
  SectorCounts counts;
  if (avoidance == Avoidance::kNone) return counts;
  const StateData& data = states_[static_cast<size_t>(module)][static_cast<size_t>(state)];
  counts.a = SumAt(occupied_, data.a, frame);
  if (avoidance == Avoidance::kA) return counts;
  counts.b = SumAt(cross_b_, data.b, frame);
  if (avoidance == Avoidance::kAB) return counts;
  counts.c = SumAt(cross_c_, data.c, frame);
  return counts;
}

SectorCells ObstacleField::Cells(int module, int state, const Pose2& frame) const {
  SectorCells cells;
  const StatePoints& pts = Points(module, state);
  auto add_cross = [](std::vector<Eigen::Vector2i>& out, const Eigen::Vector2i& c, int arm) {
    out.push_back(c);
    for (int d = 1; d <= arm; ++d) {
      out.emplace_back(c.x() - d, c.y());
      out.emplace_back(c.x() + d, c.y());
      out.emplace_back(c.x(), c.y() - d);
      out.emplace_back(c.x(), c.y() + d);
    }
  };
  for (const Eigen::Vector2d& p : pts.a) cells.a.push_back(grid_.CellOf(frame * p));
  for (const Eigen::Vector2d& p : pts.b) add_cross(cells.b, grid_.CellOf(frame * p), b_arm_cells_);
  for (const Eigen::Vector2d& p : pts.c) add_cross(cells.c, grid_.CellOf(frame * p), c_arm_cells_);
  return cells;
}

bool ObstacleField::BodyCollides(int module, int state, const Pose2& frame) const {
  const StateData& data = states_[static_cast<size_t>(module)][static_cast<size_t>(state)];
  // A body point in the interior of an occupied cell lies in that cell, within
  // body_radius_cells of the centre: Clear rules that out.
  if (Clear(frame * data.body_centre, data.body_radius_cells)) return false;
  return densik::BodyCollides(grid_, frame, data.body);
}

double ObstacleStrength(const SectorCounts& counts, const SectorWeights& weights,
                        Avoidance avoidance) {
  switch (avoidance) {
    case Avoidance::kNone:
      return 0.0;
    case Avoidance::kA:
      return weights.a * counts.a;
    case Avoidance::kAB:
      return weights.a * counts.a + weights.b * counts.b;
    case Avoidance::kABC:
      return weights.a * counts.a + weights.b * counts.b + weights.c * counts.c;
  }
  return 0.0;
}

}  // namespace densik
