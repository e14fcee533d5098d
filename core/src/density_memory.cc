#include "densik/density_memory.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "densik/se2.h"
#include "density_grid.h"

namespace densik {
namespace {

// The estimate follows where the build (section_densities.cc) moves mass, with the same snapping of
// fractions and the same coordinates, but tracks per orientation bin only a convex bound of
// the cells that may hold mass: its support function h(u) = max over the cells of u . c, in
// kDirections directions, in cell units. A convex bound does not inflate when a module turns
// it, as a box would at every module of a long chain.
constexpr double kPi = std::numbers::pi;
// Every 3 degrees: turns by multiples of 3 degrees (6-degree bins, 18-degree joints) map the
// directions onto each other exactly. A multiple of 4, so that +-x and +-y are among them.
constexpr int kDirections = 120;
constexpr double kDirectionStep = 2.0 * kPi / kDirections;
// Following costs bins x directions x states; beyond this the square bound is used.
constexpr double kMaxFollowedWork = 2e8;

using Split = internal::Split<int64_t>;
Split SplitCoordinate(double u) { return internal::SplitCoordinate<int64_t>(u); }

// The whole cells a bilinear deposit at u reaches: one, or two when u has a fraction.
int DepositCells(double u, int64_t cells[2]) {
  const Split s = SplitCoordinate(u);
  cells[0] = s.whole;
  cells[1] = s.whole + 1;
  return s.fraction > 0.0 ? 2 : 1;
}

using Support = std::array<double, kDirections>;

const std::array<Eigen::Vector2d, kDirections>& Directions() {
  static const std::array<Eigen::Vector2d, kDirections> directions = [] {
    std::array<Eigen::Vector2d, kDirections> d;
    for (int k = 0; k < kDirections; ++k) {
      d[static_cast<size_t>(k)] = {std::cos(k * kDirectionStep), std::sin(k * kDirectionStep)};
    }
    return d;
  }();
  return directions;
}

// h of a convex set turned by theta, from h of the set: h'(u) = h(R(-theta) u). Between two
// sampled directions, u = a u_j + b u_j+1 with a, b >= 0, and h(u) <= a h(u_j) + b h(u_j+1).
struct Rotation {
  explicit Rotation(double theta) {
    for (int k = 0; k < kDirections; ++k) {
      const double position = (k * kDirectionStep - theta) / kDirectionStep;
      const Split s = SplitCoordinate(position);
      Lerp& l = lerp[static_cast<size_t>(k)];
      l.lo = static_cast<int>(((s.whole % kDirections) + kDirections) % kDirections);
      l.hi = (l.lo + 1) % kDirections;
      l.a = std::sin((1.0 - s.fraction) * kDirectionStep) / std::sin(kDirectionStep);
      l.b = std::sin(s.fraction * kDirectionStep) / std::sin(kDirectionStep);
      if (s.fraction == 0.0) l = {l.lo, l.lo, 1.0, 0.0};
    }
  }
  Support Apply(const Support& h) const {
    Support out;
    for (size_t k = 0; k < out.size(); ++k) {
      const Lerp& l = lerp[k];
      out[k] = l.a * h[static_cast<size_t>(l.lo)] + l.b * h[static_cast<size_t>(l.hi)];
    }
    return out;
  }
  struct Lerp {
    int lo, hi;
    double a, b;
  };
  std::array<Lerp, kDirections> lerp;
};

// Per orientation bin, the support function of the cells that may hold mass (empty: no mass).
class SectionSupport {
 public:
  explicit SectionSupport(int bins) : supports_(static_cast<size_t>(bins)) {}
  int bins() const { return static_cast<int>(supports_.size()); }
  const std::vector<double>& support(int b) const { return supports_[static_cast<size_t>(b)]; }
  // Adds a set at continuous bin coordinate t (split between two bins when fractional).
  void Deposit(double t, const Support& h) { Deposit(SplitCoordinate(t), h); }
  void Deposit(const Split& t, const Support& h) {
    Add(t.whole, h);
    if (t.fraction > 0.0) Add(t.whole + 1, h);
  }
  // Bytes of the function: the box over every bin that holds mass, within the build's
  // histogram box of half-width `half`, times the number of such bins.
  double FunctionBytes(double half) const {
    double hi_x = -half, lo_x = half, hi_y = -half, lo_y = half, occupied = 0.0;
    constexpr size_t kX = 0, kY = kDirections / 4, kMinusX = kDirections / 2,
                     kMinusY = 3 * kDirections / 4;
    for (const std::vector<double>& h : supports_) {
      if (h.empty()) continue;
      ++occupied;
      hi_x = std::max(hi_x, std::floor(h[kX] + 1e-6));
      lo_x = std::min(lo_x, -std::floor(h[kMinusX] + 1e-6));
      hi_y = std::max(hi_y, std::floor(h[kY] + 1e-6));
      lo_y = std::min(lo_y, -std::floor(h[kMinusY] + 1e-6));
    }
    const double width = std::clamp(hi_x, -half, half) - std::clamp(lo_x, -half, half) + 1.0;
    const double height = std::clamp(hi_y, -half, half) - std::clamp(lo_y, -half, half) + 1.0;
    return (std::max(width, 0.0) * std::max(height, 0.0) * occupied + 1.0) * sizeof(uint16_t) +
           TableBytes(occupied, bins());
  }
  // The bin lists and the bracket table: occupied bins grow by push_back (at most twice their
  // count); one int and one 16-byte bracket per bin of the grid.
  static double TableBytes(double occupied, double bins) {
    return 2.0 * occupied * sizeof(int) + bins * (sizeof(int) + 4 * sizeof(int32_t));
  }

 private:
  void Add(int64_t bin, const Support& h) {
    const int64_t n = bins();
    std::vector<double>& out = supports_[static_cast<size_t>(((bin % n) + n) % n)];
    if (out.empty()) {
      out.assign(h.begin(), h.end());
      return;
    }
    for (size_t k = 0; k < h.size(); ++k) out[k] = std::max(out[k], h[k]);
  }
  std::vector<std::vector<double>> supports_;
};

Support ToSupport(const std::vector<double>& h) {
  Support s;
  std::copy(h.begin(), h.end(), s.begin());
  return s;
}

// h of the cells (x, y) with x among xs and y among ys.
Support SupportOfCells(const int64_t* xs, int nx, const int64_t* ys, int ny) {
  Support h;
  h.fill(-std::numeric_limits<double>::infinity());
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (size_t k = 0; k < h.size(); ++k) {
        const Eigen::Vector2d& u = Directions()[k];
        h[k] =
            std::max(h[k], u.x() * static_cast<double>(xs[i]) + u.y() * static_cast<double>(ys[j]));
      }
    }
  }
  return h;
}

double BinWidth(const DensityGridSpec& spec) { return 2.0 * kPi / spec.orientation_bins; }

SectionSupport SingleModule(const Module& module, const DensityGridSpec& spec) {
  SectionSupport out(spec.orientation_bins);
  for (const ModuleState& state : module.states) {
    int64_t xs[2], ys[2];
    const int nx = DepositCells(state.transform.x() / spec.cell_size, xs);
    const int ny = DepositCells(state.transform.y() / spec.cell_size, ys);
    out.Deposit((WrapAngle(state.transform.theta()) + kPi) / BinWidth(spec),
                SupportOfCells(xs, nx, ys, ny));
  }
  return out;
}

// A module added at the tip of identical modules: every plane shifts by whole cells (the
// state's translation turned to the plane's orientation, split bilinearly).
SectionSupport AppendModule(const SectionSupport& in, const Module& module,
                            const DensityGridSpec& spec) {
  SectionSupport out(in.bins());
  const double bin_width = BinWidth(spec);
  for (const ModuleState& state : module.states) {
    const Split turn = SplitCoordinate(state.transform.theta() / bin_width);
    for (int b = 0; b < in.bins(); ++b) {
      if (in.support(b).empty()) continue;
      const double theta = -kPi + b * bin_width;
      const double c = std::cos(theta);
      const double s = std::sin(theta);
      int64_t xs[2], ys[2];
      const int nx =
          DepositCells((c * state.transform.x() - s * state.transform.y()) / spec.cell_size, xs);
      const int ny =
          DepositCells((s * state.transform.x() + c * state.transform.y()) / spec.cell_size, ys);
      const Support shifts = SupportOfCells(xs, nx, ys, ny);
      Support h = ToSupport(in.support(b));
      for (size_t k = 0; k < h.size(); ++k) h[k] += shifts[k];
      out.Deposit(Split{b + turn.whole, turn.fraction}, h);
    }
  }
  return out;
}

// A module added at the base: each cell centre p moves to o + R p and its mass goes to the
// cells around, each less than a cell away along each axis.
SectionSupport PrependModule(const Module& module, const SectionSupport& in,
                             const DensityGridSpec& spec) {
  SectionSupport out(in.bins());
  const double bin_width = BinWidth(spec);
  for (const ModuleState& state : module.states) {
    const Pose2& t = state.transform;
    const Rotation rotation(t.theta());
    const Eigen::Vector2d offset(t.x() / spec.cell_size, t.y() / spec.cell_size);
    for (int b = 0; b < in.bins(); ++b) {
      if (in.support(b).empty()) continue;
      Support h = rotation.Apply(ToSupport(in.support(b)));
      for (size_t k = 0; k < h.size(); ++k) {
        const Eigen::Vector2d& u = Directions()[k];
        h[k] += u.dot(offset) + std::abs(u.x()) + std::abs(u.y());
      }
      out.Deposit(b + t.theta() / bin_width, h);
    }
  }
  return out;
}

// Cells a module can move mass by, plus one for the bilinear split: the half-width the build
// gives its histograms.
double ModuleReachCells(const Module& module, const DensityGridSpec& spec) {
  return std::ceil(module.Reach() / spec.cell_size) + 1.0;
}

// The bound for grids with too many bins to follow: the build's histogram box, every bin.
double SquareBytes(const Manipulator& manipulator, const DensityGridSpec& spec) {
  double half = 0.0, bytes = 0.0;
  for (int i = manipulator.num_modules() - 1; i >= 1; --i) {
    half += ModuleReachCells(manipulator.module(i), spec);
    const double width = 2.0 * half + 1.0;
    bytes += (width * width * spec.orientation_bins + 1.0) * sizeof(uint16_t) +
             SectionSupport::TableBytes(spec.orientation_bins, spec.orientation_bins);
  }
  return bytes;
}

double FollowedBytes(const Manipulator& manipulator, const DensityGridSpec& spec) {
  const int p = manipulator.num_modules();
  double half = ModuleReachCells(manipulator.module(p - 1), spec);
  SectionSupport support = SingleModule(manipulator.module(p - 1), spec);
  double bytes = support.FunctionBytes(half);
  for (int i = p - 3; i >= 0; --i) {
    const Module& added = manipulator.module(i + 1);
    half += ModuleReachCells(added, spec);
    support = manipulator.identical_modules() ? AppendModule(support, added, spec)
                                              : PrependModule(added, support, spec);
    bytes += support.FunctionBytes(half);
  }
  return bytes;
}

double FollowingWork(const Manipulator& manipulator, const DensityGridSpec& spec) {
  double states = 0.0;
  for (const Module& m : manipulator.modules()) states += m.states.size();
  return states * spec.orientation_bins * kDirections;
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
  // Cell counts beyond 2^52 are not exact in the doubles of the bound; such grids are beyond
  // memory anyway.
  const double half_cells = manipulator.Reach() / spec.cell_size + manipulator.num_modules();
  constexpr double kMax = static_cast<double>(std::numeric_limits<size_t>::max());
  if (!(half_cells < 0x1p52)) return std::numeric_limits<size_t>::max();
  const double bytes = FollowingWork(manipulator, spec) <= kMaxFollowedWork
                           ? FollowedBytes(manipulator, spec)
                           : SquareBytes(manipulator, spec);
  return bytes < kMax ? static_cast<size_t>(bytes) : std::numeric_limits<size_t>::max();
}

}  // namespace densik
