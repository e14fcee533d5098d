#include "densik/sectors.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>
#include <utility>

#include "densik/collision.h"

namespace densik {

namespace {

int ArmCells(double arm, double resolution) {
  if (!(arm >= 0.0) || !std::isfinite(arm)) {
    throw std::invalid_argument("sector spec: arms must be non-negative and finite");
  }
  // Saturated: a resolution fine enough to exceed this makes a grid no caller can afford,
  // which callers check before preparing one (see PadCells).
  constexpr double kMaxArmCells = 1e8;
  const double cells = std::round(arm / resolution);
  return static_cast<int>(std::clamp(cells, 1.0, kMaxArmCells));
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

// Points (length units) and a margin in cells added to their distance from a circle's centre.
using PointGroup = std::pair<const std::vector<Eigen::Vector2d>*, int>;

struct CellCircle {
  Eigen::Vector2d centre = Eigen::Vector2d::Zero();  // length units
  double radius_cells = 0.0;
};

// A circle holding every point of the groups, each grown by its group's margin: centred on
// their bounding box (the origin when there is no point), radius in map cells.
CellCircle BoundingCircle(std::span<const PointGroup> groups, double inv_resolution) {
  bool any = false;
  Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
  for (const auto& [points, margin] : groups) {
    for (const Eigen::Vector2d& q : *points) {
      lo = any ? lo.cwiseMin(q) : q;
      hi = any ? hi.cwiseMax(q) : q;
      any = true;
    }
  }
  CellCircle circle;
  circle.centre = 0.5 * (lo + hi);
  for (const auto& [points, margin] : groups) {
    for (const Eigen::Vector2d& q : *points) {
      circle.radius_cells =
          std::max(circle.radius_cells, (q - circle.centre).norm() * inv_resolution + margin);
    }
  }
  return circle;
}

}  // namespace

ObstacleField::ObstacleField(const Manipulator& manipulator, OccupancyGrid grid,
                             const SectorSpec& spec)
    : grid_(std::move(grid)),
      inv_resolution_(1.0 / grid_.resolution()),
      cos_yaw_(grid_.cos_yaw()),
      sin_yaw_(grid_.sin_yaw()),
      b_arm_cells_(ArmCells(spec.b_arm, grid_.resolution())),
      c_arm_cells_(ArmCells(spec.c_arm, grid_.resolution())),
      pad_(PadCells(spec, grid_.resolution())),
      padded_width_(grid_.width() + 2 * pad_),
      padded_height_(grid_.height() + 2 * pad_) {
  occupied_ = MakeCountGrid(0);
  cross_b_ = MakeCountGrid(b_arm_cells_);
  cross_c_ = MakeCountGrid(c_arm_cells_);
  MakeClearance();

  const int p = manipulator.num_modules();
  data_of_module_.reserve(static_cast<size_t>(p));
  for (int i = 0; i < p; ++i) {
    ModuleData module = MakeModuleData(manipulator, i);
    // Equal modules followed by equal modules have equal data (compared value by value).
    const auto same = std::find(module_data_.begin(), module_data_.end(), module);
    data_of_module_.push_back(static_cast<uint32_t>(same - module_data_.begin()));
    if (same == module_data_.end()) module_data_.push_back(std::move(module));
  }
}

ObstacleField::ModuleData ObstacleField::MakeModuleData(const Manipulator& manipulator,
                                                        int i) const {
  ModuleData module;
  for (const ModuleState& state : manipulator.module(i).states) {
    module.states.push_back(MakeStateData(manipulator, i, state));
  }
  // Lay out the points state by state, sector by sector (see ModuleData).
  auto append = [&](const std::vector<Eigen::Vector2d>& pts) {
    for (const Eigen::Vector2d& q : pts) {
      module.x.push_back(q.x() * inv_resolution_);
      module.y.push_back(q.y() * inv_resolution_);
    }
  };
  for (StateData& data : module.states) {
    data.a_begin = static_cast<uint32_t>(module.x.size());
    append(data.points.a);
    data.b_begin = static_cast<uint32_t>(module.x.size());
    append(data.points.b);
    data.c_begin = static_cast<uint32_t>(module.x.size());
    append(data.points.c);
    data.c_end = static_cast<uint32_t>(module.x.size());
  }
  return module;
}

ObstacleField::StateData ObstacleField::MakeStateData(const Manipulator& manipulator, int i,
                                                      const ModuleState& state) const {
  const int p = manipulator.num_modules();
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
  const PointGroup body[] = {{&state.body, 0}};
  const CellCircle body_circle = BoundingCircle(body, inv_resolution_);
  data.body_centre = body_circle.centre;
  data.body_radius_cells = body_circle.radius_cells;
  SetSectorCircles(data);
  return data;
}

void ObstacleField::SetSectorCircles(StateData& data) const {
  // Variant v reads the A points' cells, then (v >= 1) the crosses of b_arm_cells_ around the
  // B points, then (v >= 2) those of c_arm_cells_ around the C points.
  const PointGroup sectors[3] = {
      {&data.points.a, 0}, {&data.points.b, b_arm_cells_}, {&data.points.c, c_arm_cells_}};
  for (size_t v = 0; v < 3; ++v) {
    const CellCircle circle =
        BoundingCircle(std::span<const PointGroup>(sectors, v + 1), inv_resolution_);
    data.sectors_centre[v] = circle.centre;
    // The margin covers the rounding of the points' transform in Count: a point a hair past
    // a cell boundary is in the next cell.
    data.sectors_radius_cells[v] = circle.radius_cells + 1e-6;
  }
}

ObstacleField::CountGrid ObstacleField::MakeCountGrid(int arm) const {
  // Occupancy with a margin of pad_ + arm cells, so that the cross sums below need no bounds
  // checks (preparing a field is on the path of every request that sends its grid inline).
  const int margin = pad_ + arm;
  const int ow = grid_.width() + 2 * margin, oh = grid_.height() + 2 * margin;
  std::vector<uint8_t> occupancy(static_cast<size_t>(ow) * static_cast<size_t>(oh),
                                 grid_.outside_occupied() ? 1 : 0);
  for (int iy = 0; iy < grid_.height(); ++iy) {
    const uint8_t* row = grid_.cells().data() + static_cast<size_t>(iy) * grid_.width();
    std::copy(row, row + grid_.width(),
              occupancy.begin() + static_cast<ptrdiff_t>(iy + margin) * ow + margin);
  }
  const int stride = padded_width_ + 2;
  const uint16_t beyond = grid_.outside_occupied() ? static_cast<uint16_t>(4 * arm + 1) : 0;
  CountGrid g(static_cast<size_t>(stride) * static_cast<size_t>(padded_height_ + 2), beyond);
  for (int py = 0; py < padded_height_; ++py) {
    // Padded cell (px, py) is grid cell (px - pad_, py - pad_), occupancy cell (px + arm, ...).
    const uint8_t* centre_row = occupancy.data() + static_cast<size_t>(py + arm) * ow + arm;
    uint16_t* out = g.data() + static_cast<size_t>(py + 1) * stride + 1;
    for (int px = 0; px < padded_width_; ++px) {
      const uint8_t* c = centre_row + px;
      int count = *c;
      for (int d = 1; d <= arm; ++d) {
        count +=
            c[-d] + c[d] + c[-static_cast<ptrdiff_t>(d) * ow] + c[static_cast<ptrdiff_t>(d) * ow];
      }
      out[px] = static_cast<uint16_t>(count);
    }
  }
  return g;
}

void ObstacleField::MakeClearance() {
  const int w = grid_.width(), h = grid_.height();
  constexpr uint16_t kFar = std::numeric_limits<uint16_t>::max();
  clearance_.assign(static_cast<size_t>(w) * static_cast<size_t>(h), kFar);
  uint16_t* d = clearance_.data();
  const uint8_t* occupied = grid_.cells().data();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t k = static_cast<size_t>(y) * w + x;
      if (occupied[k] != 0) {
        d[k] = 0;
      } else if (grid_.outside_occupied()) {
        d[k] = static_cast<uint16_t>(std::min({x + 1, y + 1, w - x, h - y, int{kFar}}));
      }
    }
  }
  // Two chamfer passes over the 8-neighbourhood with unit steps: the exact Chebyshev distance
  // (saturating at kFar).
  auto relax = [](uint16_t& v, uint16_t n) {
    if (n < kFar && n + 1 < v) v = static_cast<uint16_t>(n + 1);
  };
  for (int y = 0; y < h; ++y) {
    uint16_t* row = d + static_cast<size_t>(y) * w;
    const uint16_t* up = y > 0 ? row - w : nullptr;
    for (int x = 0; x < w; ++x) {
      if (x > 0) relax(row[x], row[x - 1]);
      if (up != nullptr) {
        relax(row[x], up[x]);
        if (x > 0) relax(row[x], up[x - 1]);
        if (x + 1 < w) relax(row[x], up[x + 1]);
      }
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    uint16_t* row = d + static_cast<size_t>(y) * w;
    const uint16_t* down = y + 1 < h ? row + w : nullptr;
    for (int x = w - 1; x >= 0; --x) {
      if (x + 1 < w) relax(row[x], row[x + 1]);
      if (down != nullptr) {
        relax(row[x], down[x]);
        if (x + 1 < w) relax(row[x], down[x + 1]);
        if (x > 0) relax(row[x], down[x - 1]);
      }
    }
  }
}

bool ObstacleField::Clear(const Eigen::Vector2d& centre, double radius_cells) const {
  const Eigen::Vector2d cell = ToCells(centre);
  const double u = cell.x(), v = cell.y();
  if (!(u >= 0.0 && v >= 0.0 && u < grid_.width() && v < grid_.height())) return false;
  // A point within radius r (Euclidean, hence Chebyshev) of a point of cell c is in a cell at
  // Chebyshev distance at most r + 1 from c; an occupied cell farther than that is out of reach.
  const int d = clearance_[static_cast<size_t>(v) * static_cast<size_t>(grid_.width()) +
                           static_cast<size_t>(u)];
  return d > radius_cells + 1.0;
}

double ObstacleField::ClearRadiusCells(const Eigen::Vector2d& centre) const {
  const Eigen::Vector2d cell = ToCells(centre);
  const double u = cell.x(), v = cell.y();
  if (!(u >= 0.0 && v >= 0.0 && u < grid_.width() && v < grid_.height())) return 0.0;
  const int d = clearance_[static_cast<size_t>(v) * static_cast<size_t>(grid_.width()) +
                           static_cast<size_t>(u)];
  return std::max(0.0, d - 1.0);
}

namespace {

// Cell indices of n points (map-cell units, proximal frame) under the frame (fu, fv, c, s),
// for a count grid with a one-cell ring around `width` x `height` cells: coordinates are
// clamped to [-1, width] (the ring) before truncation, so the loop has no branch and far
// points cannot overflow the conversion. Built twice, for AVX2 and for baseline x86-64, where
// the compiler and loader support it. Not under ASan or TSan: the clones' resolver runs during
// relocation, before the sanitizer runtime is up, and its instrumentation crashes the process
// (seen with TSan: every test binary died with SIGSEGV in the resolver before main).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
__attribute__((target_clones("avx2", "default")))
#endif
void CellIndices(const double* __restrict x, const double* __restrict y, size_t n, double fu,
                 double fv, double c, double s, double width, double height, int stride,
                 int32_t* __restrict out) {
  for (size_t k = 0; k < n; ++k) {
    const double u = std::min(std::max(fu + c * x[k] - s * y[k], -1.0), width) + 1.0;
    const double v = std::min(std::max(fv + s * x[k] + c * y[k], -1.0), height) + 1.0;
    out[k] = static_cast<int32_t>(v) * stride + static_cast<int32_t>(u);
  }
}

}  // namespace

SectorCounts ObstacleField::Count(int module, int state, const Pose2& frame,
                                  Avoidance avoidance) const {
  SectorCounts counts;
  if (avoidance == Avoidance::kNone) return counts;
  const ModuleData& data = Data(module);
  const StateData& st = data.states[static_cast<size_t>(state)];
  // Every cell the sectors read lies within the variant's circle (Clear's argument): when no
  // occupied cell does, every count is zero. On the benchmark's maps 78% (A), 56% (AB) and
  // 38% (ABC) of the greedy pass's counts end here.
  const size_t variant = static_cast<size_t>(avoidance) - 1;
  if (Clear(frame * st.sectors_centre[variant], st.sectors_radius_cells[variant])) return counts;
  // Past the variant's circle, A (the body's own cells) is still empty in most counts: in 95%
  // of the benchmark's ABC counts that get here. Variant A's circle is A's alone; when it is
  // clear, A counts zero without its cells being read.
  const bool a_clear =
      avoidance != Avoidance::kA && Clear(frame * st.sectors_centre[0], st.sectors_radius_cells[0]);
  const uint32_t begin = a_clear ? st.b_begin : st.a_begin;
  const uint32_t end = avoidance == Avoidance::kA    ? st.b_begin
                       : avoidance == Avoidance::kAB ? st.c_begin
                                                     : st.c_end;
  const size_t n = end - begin;
  constexpr size_t kOnStack = 128;
  int32_t stack_index[kOnStack];
  std::vector<int32_t> heap_index;
  int32_t* index = stack_index;
  if (n > kOnStack) {
    heap_index.resize(n);
    index = heap_index.data();
  }
  // The module frame in the grid's frame: its position in cells, its axes turned by -yaw.
  const Eigen::Vector2d at = ToCells(frame.translation());
  double c = frame.cos_theta(), s = frame.sin_theta();
  if (grid_.yaw() != 0.0) {
    const double c_rot = c * cos_yaw_ + s * sin_yaw_;
    s = s * cos_yaw_ - c * sin_yaw_;
    c = c_rot;
  }
  CellIndices(data.x.data() + begin, data.y.data() + begin, n, at.x() + pad_, at.y() + pad_, c, s,
              padded_width_, padded_height_, padded_width_ + 2, index);
  auto sum = [&](const CountGrid& g, uint32_t from, uint32_t to) {
    int total = 0;
    for (uint32_t k = from - begin; k < to - begin; ++k) {
      total += g[static_cast<size_t>(index[k])];
    }
    return total;
  };
  counts.a = a_clear ? 0 : sum(occupied_, st.a_begin, st.b_begin);
  if (avoidance == Avoidance::kA) return counts;
  counts.b = sum(cross_b_, st.b_begin, st.c_begin);
  if (avoidance == Avoidance::kAB) return counts;
  counts.c = sum(cross_c_, st.c_begin, st.c_end);
  return counts;
}

int ObstacleField::PadCells(const SectorSpec& spec, double resolution) {
  return std::max(ArmCells(spec.b_arm, resolution), ArmCells(spec.c_arm, resolution));
}

size_t ObstacleField::memory_bytes() const {
  size_t bytes = grid_.cells().capacity() + (occupied_.capacity() + cross_b_.capacity() +
                                             cross_c_.capacity() + clearance_.capacity()) *
                                                sizeof(uint16_t);
  bytes += data_of_module_.capacity() * sizeof(uint32_t);
  for (const ModuleData& m : module_data_) {
    bytes += (m.x.capacity() + m.y.capacity()) * sizeof(double);
    for (const StateData& st : m.states) {
      bytes += sizeof(StateData) + (st.points.a.capacity() + st.points.b.capacity() +
                                    st.points.c.capacity() + st.body.capacity()) *
                                       sizeof(Eigen::Vector2d);
    }
  }
  return bytes;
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
  const StateData& data = Data(module).states[static_cast<size_t>(state)];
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
