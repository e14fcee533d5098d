#include "densik/density_memory.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "densik/se2.h"

namespace densik {
namespace {

// The estimate follows where the build (density.cc) moves mass, with the same snapping of
// fractions and the same coordinates, but tracks per orientation bin only the box of cells
// that may hold mass instead of the masses themselves.
constexpr double kSnap = 1e-9;
constexpr double kPi = std::numbers::pi;
// Beyond this many bins, counting them all costs less than following them, and the bound is
// astronomically large either way.
constexpr int kMaxFollowedBins = 1 << 16;

struct Split {
  int64_t whole;
  double fraction;
};

Split SplitCoordinate(double u) {
  double whole = std::floor(u);
  double fraction = u - whole;
  if (fraction < kSnap) {
    fraction = 0.0;
  } else if (fraction > 1.0 - kSnap) {
    whole += 1.0;
    fraction = 0.0;
  }
  return {static_cast<int64_t>(whole), fraction};
}

// The cells a bilinear deposit at coordinates in [lo, hi] reaches: the whole part of lo to
// the whole part of hi, plus one when hi has a fraction.
struct Range {
  int64_t lo;
  int64_t hi;
};
Range DepositRange(double lo, double hi) {
  const Split a = SplitCoordinate(lo);
  const Split b = SplitCoordinate(hi);
  return {a.whole, b.whole + (b.fraction > 0.0 ? 1 : 0)};
}

// A box of cells, possibly empty.
struct Box {
  int64_t lo_x = 1, hi_x = 0, lo_y = 1, hi_y = 0;
  bool empty() const { return lo_x > hi_x; }
  void Add(const Box& o) {
    if (o.empty()) return;
    if (empty()) {
      *this = o;
      return;
    }
    lo_x = std::min(lo_x, o.lo_x);
    hi_x = std::max(hi_x, o.hi_x);
    lo_y = std::min(lo_y, o.lo_y);
    hi_y = std::max(hi_y, o.hi_y);
  }
  double cells() const {
    return empty() ? 0.0
                   : static_cast<double>(hi_x - lo_x + 1) * static_cast<double>(hi_y - lo_y + 1);
  }
};

// Per orientation bin, the box that may hold mass.
class SectionSupport {
 public:
  explicit SectionSupport(int bins) : boxes_(static_cast<size_t>(bins)) {}
  int bins() const { return static_cast<int>(boxes_.size()); }
  const Box& box(int b) const { return boxes_[static_cast<size_t>(b)]; }
  // Adds a box at continuous bin coordinate t (split between two bins when fractional).
  void Deposit(double t, const Box& cells) { Deposit(SplitCoordinate(t), cells); }
  void Deposit(const Split& t, const Box& cells) {
    At(t.whole).Add(cells);
    if (t.fraction > 0.0) At(t.whole + 1).Add(cells);
  }
  // Bytes of the function: the box over every bin that holds mass, for each such bin.
  double FunctionBytes() const {
    Box all;
    double occupied = 0.0;
    for (const Box& b : boxes_) {
      all.Add(b);
      occupied += !b.empty();
    }
    return (all.cells() * occupied + 1.0) * sizeof(uint16_t) + TableBytes(occupied, bins());
  }
  // The bin lists and the bracket table: occupied bins grow by push_back (at most twice their
  // count); one int and one 16-byte bracket per bin of the grid.
  static double TableBytes(double occupied, double bins) {
    return 2.0 * occupied * sizeof(int) + bins * (sizeof(int) + 4 * sizeof(int32_t));
  }

 private:
  Box& At(int64_t b) {
    const int64_t n = bins();
    return boxes_[static_cast<size_t>(((b % n) + n) % n)];
  }
  std::vector<Box> boxes_;
};

double BinWidth(const DensityGridSpec& spec) { return 2.0 * kPi / spec.orientation_bins; }

SectionSupport SingleModule(const Module& module, const DensityGridSpec& spec) {
  SectionSupport out(spec.orientation_bins);
  for (const ModuleState& state : module.states) {
    const Range x =
        DepositRange(state.transform.x() / spec.cell_size, state.transform.x() / spec.cell_size);
    const Range y =
        DepositRange(state.transform.y() / spec.cell_size, state.transform.y() / spec.cell_size);
    out.Deposit((WrapAngle(state.transform.theta()) + kPi) / BinWidth(spec),
                Box{x.lo, x.hi, y.lo, y.hi});
  }
  return out;
}

// A module added at the tip of identical modules: every plane shifts by the state's
// translation turned to the plane's orientation.
SectionSupport AppendModule(const SectionSupport& in, const Module& module,
                            const DensityGridSpec& spec) {
  SectionSupport out(in.bins());
  const double bin_width = BinWidth(spec);
  for (const ModuleState& state : module.states) {
    const Split turn = SplitCoordinate(state.transform.theta() / bin_width);
    for (int b = 0; b < in.bins(); ++b) {
      const Box& cells = in.box(b);
      if (cells.empty()) continue;
      const double theta = -kPi + b * bin_width;
      const double c = std::cos(theta);
      const double s = std::sin(theta);
      const double ox = (c * state.transform.x() - s * state.transform.y()) / spec.cell_size;
      const double oy = (s * state.transform.x() + c * state.transform.y()) / spec.cell_size;
      const Range dx = DepositRange(ox, ox);
      const Range dy = DepositRange(oy, oy);
      out.Deposit(
          Split{b + turn.whole, turn.fraction},
          Box{cells.lo_x + dx.lo, cells.hi_x + dx.hi, cells.lo_y + dy.lo, cells.hi_y + dy.hi});
    }
  }
  return out;
}

// A module added at the base: each cell centre moves by the state's full transform. A box's
// image is bounded by its corners' images.
SectionSupport PrependModule(const Module& module, const SectionSupport& in,
                             const DensityGridSpec& spec) {
  SectionSupport out(in.bins());
  const double bin_width = BinWidth(spec);
  for (const ModuleState& state : module.states) {
    const Pose2& t = state.transform;
    const double ox = t.x() / spec.cell_size;
    const double oy = t.y() / spec.cell_size;
    for (int b = 0; b < in.bins(); ++b) {
      const Box& cells = in.box(b);
      if (cells.empty()) continue;
      double lo_u = std::numeric_limits<double>::infinity(), hi_u = -lo_u;
      double lo_v = lo_u, hi_v = hi_u;
      for (const int64_t ix : {cells.lo_x, cells.hi_x}) {
        for (const int64_t iy : {cells.lo_y, cells.hi_y}) {
          const double u = ox + t.cos_theta() * ix - t.sin_theta() * iy;
          const double v = oy + t.sin_theta() * ix + t.cos_theta() * iy;
          lo_u = std::min(lo_u, u);
          hi_u = std::max(hi_u, u);
          lo_v = std::min(lo_v, v);
          hi_v = std::max(hi_v, v);
        }
      }
      const Range x = DepositRange(lo_u, hi_u);
      const Range y = DepositRange(lo_v, hi_v);
      out.Deposit(b + t.theta() / bin_width, Box{x.lo, x.hi, y.lo, y.hi});
    }
  }
  return out;
}

// Cells a module can move mass by, plus one for the bilinear split (as the build sizes its
// histograms): the bound for grids with too many bins to follow.
double ModuleReachCells(const Module& module, const DensityGridSpec& spec) {
  return std::ceil(module.Reach() / spec.cell_size) + 1.0;
}

double UnfollowedBytes(const Manipulator& manipulator, const DensityGridSpec& spec) {
  const int p = manipulator.num_modules();
  double half = 0.0, bytes = 0.0;
  for (int i = p - 1; i >= 1; --i) {
    half += ModuleReachCells(manipulator.module(i), spec);
    const double width = 2.0 * half + 1.0;
    bytes += (width * width * spec.orientation_bins + 1.0) * sizeof(uint16_t) +
             SectionSupport::TableBytes(spec.orientation_bins, spec.orientation_bins);
  }
  return bytes;
}

double FollowedBytes(const Manipulator& manipulator, const DensityGridSpec& spec) {
  const int p = manipulator.num_modules();
  SectionSupport support = SingleModule(manipulator.module(p - 1), spec);
  double bytes = support.FunctionBytes();
  for (int i = p - 3; i >= 0; --i) {
    const Module& added = manipulator.module(i + 1);
    support = manipulator.identical_modules() ? AppendModule(support, added, spec)
                                              : PrependModule(added, support, spec);
    bytes += support.FunctionBytes();
  }
  return bytes;
}

void ValidateSpec(const DensityGridSpec& spec) {
  if (!(spec.cell_size > 0.0) || !std::isfinite(spec.cell_size)) {
    throw std::invalid_argument("density grid: cell_size must be positive and finite");
  }
  if (spec.orientation_bins < 1) {
    throw std::invalid_argument("density grid: orientation_bins must be >= 1");
  }
}

}  // namespace

size_t EstimateDensityMemoryBytes(const Manipulator& manipulator, const DensityGridSpec& spec) {
  ValidateSpec(spec);
  if (manipulator.num_modules() < 2) return 0;
  // Cell counts beyond 2^62 would overflow the boxes; such grids are beyond memory anyway.
  const double half_cells = manipulator.Reach() / spec.cell_size + manipulator.num_modules();
  constexpr double kMax = static_cast<double>(std::numeric_limits<size_t>::max());
  if (!(half_cells < 0x1p62)) return std::numeric_limits<size_t>::max();
  const double bytes = spec.orientation_bins <= kMaxFollowedBins
                           ? FollowedBytes(manipulator, spec)
                           : UnfollowedBytes(manipulator, spec);
  return bytes < kMax ? static_cast<size_t>(bytes) : std::numeric_limits<size_t>::max();
}

}  // namespace densik
