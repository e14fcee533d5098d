#include "densik/sectors.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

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
  cross_b_ = MakeCrossCounts(b_arm_cells_);
  cross_c_ = MakeCrossCounts(c_arm_cells_);

  const int p = manipulator.num_modules();
  points_.resize(static_cast<size_t>(p));
  for (int i = 0; i < p; ++i) {
    const Module& module = manipulator.module(i);
    for (const ModuleState& state : module.states) {
      StatePoints pts;
      pts.a = SampleBody(state.body, grid_.resolution());
      if (i + 1 < p) {
        for (const ModuleState& next : manipulator.module(i + 1).states) {
          const Pose2 end1 = state.transform * next.transform;
          pts.b.push_back(end1.translation());
          if (i + 2 < p) {
            for (const ModuleState& after : manipulator.module(i + 2).states) {
              pts.c.push_back((end1 * after.transform).translation());
            }
          }
        }
      }
      points_[static_cast<size_t>(i)].push_back(std::move(pts));
    }
  }
}

ObstacleField::CrossCounts ObstacleField::MakeCrossCounts(int arm) const {
  CrossCounts cross;
  cross.arm = arm;
  cross.padded_width = grid_.width() + 2 * arm;
  cross.padded_height = grid_.height() + 2 * arm;
  cross.outside = grid_.outside_occupied() ? static_cast<uint16_t>(4 * arm + 1) : 0;
  cross.counts.resize(static_cast<size_t>(cross.padded_width) *
                      static_cast<size_t>(cross.padded_height));
  for (int py = 0; py < cross.padded_height; ++py) {
    for (int px = 0; px < cross.padded_width; ++px) {
      const int ix = px - arm, iy = py - arm;
      int count = grid_.Occupied(ix, iy) ? 1 : 0;
      for (int d = 1; d <= arm; ++d) {
        count += grid_.Occupied(ix - d, iy) + grid_.Occupied(ix + d, iy) +
                 grid_.Occupied(ix, iy - d) + grid_.Occupied(ix, iy + d);
      }
      cross.counts[static_cast<size_t>(py) * cross.padded_width + px] =
          static_cast<uint16_t>(count);
    }
  }
  return cross;
}

Eigen::Vector2i ObstacleField::Cell(const Eigen::Vector2d& world) const {
  return grid_.CellOf(world);
}

int ObstacleField::CrossAt(const CrossCounts& cross, const Eigen::Vector2d& world) const {
  const double inv = 1.0 / grid_.resolution();
  const double u = (world.x() - grid_.origin().x()) * inv + cross.arm;
  const double v = (world.y() - grid_.origin().y()) * inv + cross.arm;
  if (!(u >= 0.0 && v >= 0.0 && u < cross.padded_width && v < cross.padded_height)) {
    return cross.outside;
  }
  return cross.counts[static_cast<size_t>(v) * static_cast<size_t>(cross.padded_width) +
                      static_cast<size_t>(u)];
}

SectorCounts ObstacleField::Count(int module, int state, const Pose2& frame,
                                  Avoidance avoidance) const {
  SectorCounts counts;
  if (avoidance == Avoidance::kNone) return counts;
  const StatePoints& pts = Points(module, state);
  for (const Eigen::Vector2d& p : pts.a) counts.a += grid_.OccupiedAt(frame * p);
  if (avoidance == Avoidance::kA) return counts;
  for (const Eigen::Vector2d& p : pts.b) counts.b += CrossAt(cross_b_, frame * p);
  if (avoidance == Avoidance::kAB) return counts;
  for (const Eigen::Vector2d& p : pts.c) counts.c += CrossAt(cross_c_, frame * p);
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
  for (const Eigen::Vector2d& p : pts.a) cells.a.push_back(Cell(frame * p));
  for (const Eigen::Vector2d& p : pts.b) add_cross(cells.b, Cell(frame * p), b_arm_cells_);
  for (const Eigen::Vector2d& p : pts.c) add_cross(cells.c, Cell(frame * p), c_arm_cells_);
  return cells;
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
