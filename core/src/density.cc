#include "densik/density.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <thread>

namespace densik {

namespace {

constexpr double kPi = std::numbers::pi;
// Fractions this close to a whole cell or bin are snapped to it, so that transforms which land
// exactly on a cell or bin centre (18-degree joints on 6-degree bins) do not smear a rounding
// error's worth of mass into the neighbouring bin, which would fill the empty teeth of the
// orientation comb.
constexpr double kSnap = 1e-9;

// A whole number of cells (or bins) plus the fraction beyond it, in [0, 1).
struct Split {
  int whole;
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
  return {static_cast<int>(whole), fraction};
}

// A histogram over the square box [-half, half]^2 of cells and every orientation bin, in
// double precision while it is being built. Planes are allocated when first written: a chain
// on the orientation comb fills a third of them, and zeroing the others dominated the build.
class DenseHistogram {
 public:
  DenseHistogram(int half, int bins)
      : half_(half), width_(2 * half + 1), bins_(bins), planes_(static_cast<size_t>(bins)) {}

  int half() const { return half_; }
  int width() const { return width_; }
  int bins() const { return bins_; }
  size_t plane_size() const { return static_cast<size_t>(width_) * width_; }
  // The plane of a bin, allocated (zeroed) on first use. Distinct bins may be written from
  // distinct threads.
  double* plane(int bin) {
    std::vector<double>& p = planes_[static_cast<size_t>(bin)];
    if (p.empty()) p.assign(plane_size(), 0.0);
    return p.data();
  }
  // The plane of a bin, or nullptr when nothing was written to it.
  const double* plane(int bin) const {
    const std::vector<double>& p = planes_[static_cast<size_t>(bin)];
    return p.empty() ? nullptr : p.data();
  }

  bool PlaneEmpty(int bin) const {
    const double* p = plane(bin);
    return p == nullptr || std::all_of(p, p + plane_size(), [](double v) { return v == 0.0; });
  }

  // Adds `mass` at a continuous position given in cells (u, v) and bins (t), split
  // (tri)linearly among the nearest cell and bin centres so that mass and centroid are kept.
  void Deposit(double u, double v, double t, double mass) {
    const Split sx = SplitCoordinate(u);
    const Split sy = SplitCoordinate(v);
    const Split st = SplitCoordinate(t);
    for (int ct = 0; ct < 2; ++ct) {
      const double wt = ct ? st.fraction : 1.0 - st.fraction;
      if (wt == 0.0) continue;
      const int bin = Wrap(st.whole + ct);
      for (int cy = 0; cy < 2; ++cy) {
        const double wy = cy ? sy.fraction : 1.0 - sy.fraction;
        if (wy == 0.0) continue;
        for (int cx = 0; cx < 2; ++cx) {
          const double wx = cx ? sx.fraction : 1.0 - sx.fraction;
          if (wx == 0.0) continue;
          At(sx.whole + cx, sy.whole + cy, bin) += mass * wt * wy * wx;
        }
      }
    }
  }

  double& At(int ix, int iy, int bin) {
    if (ix < -half_ || ix > half_ || iy < -half_ || iy > half_) {
      throw std::logic_error("density build: mass pushed outside the histogram box");
    }
    return plane(bin)[static_cast<size_t>(iy + half_) * width_ + (ix + half_)];
  }

  int Wrap(int bin) const { return ((bin % bins_) + bins_) % bins_; }

  // Read-only view of every plane (nullptr for an empty one).
  std::vector<const double*> PlanePointers() const {
    std::vector<const double*> out;
    for (int b = 0; b < bins_; ++b) out.push_back(plane(b));
    return out;
  }

 private:
  int half_;
  int width_;
  int bins_;
  std::vector<std::vector<double>> planes_;
};

void ValidateSpec(const DensityGridSpec& spec) {
  if (!(spec.cell_size > 0.0) || !std::isfinite(spec.cell_size)) {
    throw std::invalid_argument("density grid: cell_size must be positive and finite");
  }
  if (spec.orientation_bins < 1) {
    throw std::invalid_argument("density grid: orientation_bins must be >= 1");
  }
}

double BinWidth(const DensityGridSpec& spec) { return 2.0 * kPi / spec.orientation_bins; }

// Cells a module can move mass by, plus one for the bilinear split.
int ModuleReachCells(const Module& module, const DensityGridSpec& spec) {
  return static_cast<int>(std::ceil(module.Reach() / spec.cell_size)) + 1;
}

// Position of a pose in the histogram's continuous coordinates.
double CellCoordinate(double length, const DensityGridSpec& spec) {
  return length / spec.cell_size;
}
double BinCoordinate(double theta, const DensityGridSpec& spec) {
  return (WrapAngle(theta) + kPi) / BinWidth(spec);
}

DenseHistogram SingleModule(const Module& module, const DensityGridSpec& spec) {
  DenseHistogram h(ModuleReachCells(module, spec), spec.orientation_bins);
  for (const ModuleState& state : module.states) {
    h.Deposit(CellCoordinate(state.transform.x(), spec), CellCoordinate(state.transform.y(), spec),
              BinCoordinate(state.transform.theta(), spec), 1.0);
  }
  return h;
}

int ThreadCount(const DensityBuildOptions& options) {
  if (options.threads > 0) return options.threads;
  return std::max(1u, std::thread::hardware_concurrency());
}

// rho_out = rho_in * rho_module: the module appended at the distal end of the chain. Every
// cell of orientation plane b moves by the same offset R(theta_b) * t_s for state s, so each
// output plane is a sum of shifted, bilinearly weighted copies of input planes. Output planes
// are independent and are computed in parallel.
DenseHistogram AppendModule(const DenseHistogram& in, const Module& module,
                            const DensityGridSpec& spec, const DensityBuildOptions& options) {
  const int bins = in.bins();
  DenseHistogram out(in.half() + ModuleReachCells(module, spec), bins);
  std::vector<bool> empty(static_cast<size_t>(bins));
  for (int b = 0; b < bins; ++b) empty[static_cast<size_t>(b)] = in.PlaneEmpty(b);

  const double bin_width = BinWidth(spec);
  const int in_width = in.width();
  const int out_width = out.width();
  const int margin = out.half() - in.half();

  auto build_plane = [&](int out_bin) {
    double* dst = nullptr;
    for (const ModuleState& state : module.states) {
      const Split turn = SplitCoordinate(state.transform.theta() / bin_width);
      for (int ct = 0; ct < 2; ++ct) {
        const double wt = ct ? turn.fraction : 1.0 - turn.fraction;
        if (wt == 0.0) continue;
        const int in_bin = out.Wrap(out_bin - turn.whole - ct);
        if (empty[static_cast<size_t>(in_bin)]) continue;
        const double theta = -kPi + in_bin * bin_width;
        const double c = std::cos(theta);
        const double s = std::sin(theta);
        const Split ox = SplitCoordinate(
            CellCoordinate(c * state.transform.x() - s * state.transform.y(), spec));
        const Split oy = SplitCoordinate(
            CellCoordinate(s * state.transform.x() + c * state.transform.y(), spec));
        const double* src = in.plane(in_bin);
        if (dst == nullptr) dst = out.plane(out_bin);
        for (int cy = 0; cy < 2; ++cy) {
          const double wy = cy ? oy.fraction : 1.0 - oy.fraction;
          if (wy == 0.0) continue;
          for (int cx = 0; cx < 2; ++cx) {
            const double wx = cx ? ox.fraction : 1.0 - ox.fraction;
            if (wx == 0.0) continue;
            const double w = wt * wy * wx;
            const int shift_x = margin + ox.whole + cx;
            const int shift_y = margin + oy.whole + cy;
            for (int iy = 0; iy < in_width; ++iy) {
              const double* src_row = src + static_cast<size_t>(iy) * in_width;
              double* dst_row = dst + static_cast<size_t>(iy + shift_y) * out_width + shift_x;
              for (int ix = 0; ix < in_width; ++ix) dst_row[ix] += w * src_row[ix];
            }
          }
        }
      }
    }
  };

  std::atomic<int> next_bin{0};
  auto worker = [&] {
    for (int b = next_bin++; b < bins; b = next_bin++) build_plane(b);
  };
  const int threads = std::min(ThreadCount(options), bins);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  return out;
}

// rho_out = rho_module * rho_in: the module added at the base of the chain (eq. 6 for modules
// that differ). Each cell's centre is moved by the state's full transform and its mass split
// among the nearest cells.
DenseHistogram PrependModule(const Module& module, const DenseHistogram& in,
                             const DensityGridSpec& spec) {
  const int bins = in.bins();
  DenseHistogram out(in.half() + ModuleReachCells(module, spec), bins);
  const double bin_width = BinWidth(spec);
  const int half = in.half();
  for (const ModuleState& state : module.states) {
    const Pose2& t = state.transform;
    const double turn_bins = t.theta() / bin_width;
    const double ox = CellCoordinate(t.x(), spec);
    const double oy = CellCoordinate(t.y(), spec);
    for (int b = 0; b < bins; ++b) {
      if (in.PlaneEmpty(b)) continue;
      const double* src = in.plane(b);
      for (int iy = -half; iy <= half; ++iy) {
        for (int ix = -half; ix <= half; ++ix) {
          const double mass = src[static_cast<size_t>(iy + half) * in.width() + (ix + half)];
          if (mass == 0.0) continue;
          out.Deposit(ox + t.cos_theta() * ix - t.sin_theta() * iy,
                      oy + t.sin_theta() * ix + t.cos_theta() * iy, b + turn_bins, mass);
        }
      }
    }
  }
  return out;
}

DensityFunction Compress(const DenseHistogram& h, const DensityGridSpec& spec,
                         const DensityBuildOptions& options) {
  return DensityFunction::FromPlanes(spec, -h.half(), -h.half(), h.width(), h.width(),
                                     h.PlanePointers(), options.fold_mirror_symmetry);
}

}  // namespace

uint16_t EncodeDensity(double value, double scale) {
  if (!(value > 0.0) || !(scale > 0.0)) return 0;
  const double relative = std::min(value / scale, 1.0);
  if (relative < 0x1p-62) return 0;  // below the smallest code
  uint32_t bits = std::bit_cast<uint32_t>(static_cast<float>(relative));
  bits += uint32_t{1} << 12;  // round the 13 dropped mantissa bits to nearest
  return static_cast<uint16_t>((bits >> 13) - (uint32_t{64} << 10));
}

DensityFunction DensityFunction::FromDense(const DensityGridSpec& spec, int min_ix, int min_iy,
                                           int size_x, int size_y, const std::vector<double>& dense,
                                           bool fold_mirror_symmetry) {
  ValidateSpec(spec);
  const size_t plane =
      static_cast<size_t>(std::max(size_x, 0)) * static_cast<size_t>(std::max(size_y, 0));
  if (size_x < 0 || size_y < 0 ||
      dense.size() != plane * static_cast<size_t>(spec.orientation_bins)) {
    throw std::invalid_argument("density: dense values do not match the box");
  }
  std::vector<const double*> planes;
  for (int b = 0; b < spec.orientation_bins; ++b) planes.push_back(dense.data() + b * plane);
  return FromPlanes(spec, min_ix, min_iy, size_x, size_y, planes, fold_mirror_symmetry);
}

DensityFunction DensityFunction::FromPlanes(const DensityGridSpec& spec, int min_ix, int min_iy,
                                            int size_x, int size_y,
                                            const std::vector<const double*>& planes,
                                            bool fold_mirror_symmetry) {
  const int bins = spec.orientation_bins;
  auto value = [&](int b, int ix, int iy) {
    const double* p = planes[static_cast<size_t>(b)];
    return p == nullptr ? 0.0 : p[static_cast<size_t>(iy) * size_x + ix];
  };
  DensityFunction f;
  f.spec_ = spec;
  f.inv_cell_size_ = 1.0 / spec.cell_size;
  f.inv_bin_width_ = 1.0 / BinWidth(spec);
  f.plane_of_bin_.assign(static_cast<size_t>(bins), -1);

  // Keep the bins that hold mass, and the smallest box holding all of it.
  int lo_x = size_x, hi_x = -1, lo_y = size_y, hi_y = -1;
  for (int b = 0; b < bins; ++b) {
    bool any = false;
    for (int iy = 0; iy < size_y; ++iy) {
      for (int ix = 0; ix < size_x; ++ix) {
        if (value(b, ix, iy) != 0.0) {
          any = true;
          lo_x = std::min(lo_x, ix);
          hi_x = std::max(hi_x, ix);
          lo_y = std::min(lo_y, iy);
          hi_y = std::max(hi_y, iy);
        }
      }
    }
    if (any) {
      f.plane_of_bin_[static_cast<size_t>(b)] = static_cast<int>(f.occupied_bins_.size());
      f.occupied_bins_.push_back(b);
    }
  }
  if (f.occupied_bins_.empty()) return f;

  f.min_ix_ = min_ix + lo_x;
  f.min_iy_ = min_iy + lo_y;
  f.size_x_ = hi_x - lo_x + 1;
  f.size_y_ = hi_y - lo_y + 1;
  f.scale_ = 0.0;
  for (int b : f.occupied_bins_) {
    for (int iy = 0; iy < size_y; ++iy) {
      for (int ix = 0; ix < size_x; ++ix) f.scale_ = std::max(f.scale_, value(b, ix, iy));
    }
  }

  // Mirror symmetry: a chain whose states come in mirror pairs (x, y, theta) and
  // (x, -y, -theta), as a revolute module's do, has rho(x, y, theta) = rho(x, -y, -theta).
  // Then only the cells at y >= 0 are stored, each the mean of the two mirror cells: half the
  // memory a solve reads at random. Bin b mirrors to bin (bins - b) mod bins (DensityGridSpec).
  auto mirror_bin = [bins](int b) { return (bins - b) % bins; };
  // A cell at absolute row y of the given box, the box's own index of row y.
  auto local_row = [min_iy](int y) { return y - min_iy; };
  bool mirrored = fold_mirror_symmetry && f.min_iy_ == -(f.min_iy_ + f.size_y_ - 1);
  for (size_t p = 0; mirrored && p < f.occupied_bins_.size(); ++p) {
    mirrored = f.plane_of_bin_[static_cast<size_t>(mirror_bin(f.occupied_bins_[p]))] >= 0;
  }
  // Rounding in the convolution leaves mirror cells unequal in the last bits only; far below
  // the 2^-11 precision of a code.
  const double tolerance = 1e-9 * f.scale_;
  for (size_t p = 0; mirrored && p < f.occupied_bins_.size(); ++p) {
    const int b = f.occupied_bins_[p];
    for (int y = f.min_iy_; mirrored && y <= 0; ++y) {
      for (int ix = lo_x; ix <= hi_x; ++ix) {
        if (std::abs(value(b, ix, local_row(y)) - value(mirror_bin(b), ix, local_row(-y))) >
            tolerance) {
          mirrored = false;
          break;
        }
      }
    }
  }
  f.mirrored_ = mirrored;
  f.stored_min_iy_ = mirrored ? 0 : f.min_iy_;
  f.stored_size_y_ = mirrored ? (f.size_y_ + 1) / 2 : f.size_y_;

  const size_t out_plane = static_cast<size_t>(f.size_x_) * static_cast<size_t>(f.stored_size_y_);
  const size_t num_planes = f.occupied_bins_.size();
  f.codes_.assign(out_plane * num_planes + 1, 0);
  for (size_t p = 0; p < num_planes; ++p) {
    const int b = f.occupied_bins_[p];
    for (int row = 0; row < f.stored_size_y_; ++row) {
      const int y = f.stored_min_iy_ + row;
      for (int ix = 0; ix < f.size_x_; ++ix) {
        double v = value(b, ix + lo_x, local_row(y));
        if (mirrored) v = 0.5 * (v + value(mirror_bin(b), ix + lo_x, local_row(-y)));
        const size_t cell =
            static_cast<size_t>(row) * static_cast<size_t>(f.size_x_) + static_cast<size_t>(ix);
        f.codes_[cell * num_planes + p] = EncodeDensity(v, f.scale_);
      }
    }
  }

  f.BuildOrientationTables();
  return f;
}

void DensityFunction::BuildOrientationTables() {
  const int bins = spec_.orientation_bins;
  plane_of_bin_.assign(static_cast<size_t>(bins), -1);
  for (size_t p = 0; p < occupied_bins_.size(); ++p) {
    plane_of_bin_[static_cast<size_t>(occupied_bins_[p])] = static_cast<int>(p);
  }
  brackets_.assign(static_cast<size_t>(bins), Bracket{});
  if (occupied_bins_.empty()) return;
  auto plane_at = [&](int bin) {
    return plane_of_bin_[static_cast<size_t>((bin % bins + bins) % bins)];
  };
  for (int b = 0; b < bins; ++b) {
    int below = 0, above = 0;
    while (plane_at(b - below) < 0) ++below;
    while (plane_at(b + 1 + above) < 0) ++above;
    Bracket& bracket = brackets_[static_cast<size_t>(b)];
    bracket.plane_lo = plane_at(b - below);
    bracket.plane_hi = plane_at(b + 1 + above);
    bracket.pos_lo = b - below;
    bracket.span = 1 + above + below;
  }
}

DensityFunction DensityFunction::FromCodes(const DensityGridSpec& spec, int min_ix, int min_iy,
                                           int size_x, int size_y, std::vector<int> occupied_bins,
                                           double scale, std::span<const uint16_t> codes,
                                           bool mirrored) {
  ValidateSpec(spec);
  DensityFunction f;
  f.spec_ = spec;
  f.inv_cell_size_ = 1.0 / spec.cell_size;
  f.inv_bin_width_ = 1.0 / BinWidth(spec);
  if (occupied_bins.empty()) {
    if (!codes.empty()) throw std::invalid_argument("density codes: codes without a bin");
    return f;
  }
  if (size_x <= 0 || size_y <= 0 || !(scale >= 0.0) || !std::isfinite(scale)) {
    throw std::invalid_argument("density codes: bad box or scale");
  }
  for (size_t k = 0; k < occupied_bins.size(); ++k) {
    if (occupied_bins[k] < 0 || occupied_bins[k] >= spec.orientation_bins ||
        (k > 0 && occupied_bins[k] <= occupied_bins[k - 1])) {
      throw std::invalid_argument("density codes: bins out of range or not ascending");
    }
  }
  int stored_rows = size_y;
  if (mirrored) {
    // The box is symmetric about y = 0 and so are the bins; the rows y >= 0 are stored.
    if (int64_t{min_iy} != -(int64_t{min_iy} + size_y - 1)) {
      throw std::invalid_argument("density codes: a mirrored box must be symmetric about y = 0");
    }
    const int bins = spec.orientation_bins;
    for (int b : occupied_bins) {
      if (!std::binary_search(occupied_bins.begin(), occupied_bins.end(), (bins - b) % bins)) {
        throw std::invalid_argument("density codes: the bins of a mirrored function are not");
      }
    }
    stored_rows = (size_y + 1) / 2;
  }
  // plane * bins + 1 codes, compared without forming the product: a box of 2^30 x 2^30 cells
  // in 16 bins wraps it to 0 and would pass with a single code.
  const size_t plane = static_cast<size_t>(size_x) * static_cast<size_t>(stored_rows);
  const size_t bins = occupied_bins.size();
  if (codes.empty() || plane > (codes.size() - 1) / bins || plane * bins != codes.size() - 1 ||
      codes.back() != 0) {
    throw std::invalid_argument("density codes: size does not match the box and bins");
  }
  f.min_ix_ = min_ix;
  f.min_iy_ = min_iy;
  f.size_x_ = size_x;
  f.size_y_ = size_y;
  f.mirrored_ = mirrored;
  f.stored_min_iy_ = mirrored ? 0 : min_iy;
  f.stored_size_y_ = stored_rows;
  f.occupied_bins_ = std::move(occupied_bins);
  f.scale_ = scale;
  f.codes_.assign(codes.begin(), codes.end());
  f.BuildOrientationTables();
  return f;
}

namespace {
// Nearest integer of a cell coordinate without a libm call; exact halves round up. Inputs
// beyond +-2^30 cells are far outside any box and map to a value outside it too.
inline int NearestCell(double u) {
  constexpr double kOffset = 1073741824.0;  // 2^30: makes the truncation a floor
  if (!(u > -kOffset && u < kOffset)) return std::numeric_limits<int>::min();
  return static_cast<int>(static_cast<int64_t>(u + kOffset + 0.5) - static_cast<int64_t>(kOffset));
}
}  // namespace

inline DensityFunction::Location DensityFunction::Locate(const Pose2& pose) const {
  // In 64 bits: NearestCell gives INT_MIN far outside, and a box may start anywhere.
  // A mirrored function reads a pose below the x axis at its mirror image (x, -y, -theta).
  // Selects, not a branch: the sign of y is random from one lookup to the next.
  const double sign = mirrored_ && pose.y() < 0.0 ? -1.0 : 1.0;
  const int64_t ix = int64_t{NearestCell(pose.x() * inv_cell_size_)} - min_ix_;
  const int64_t iy = int64_t{NearestCell(sign * pose.y() * inv_cell_size_)} - stored_min_iy_;
  if (ix < 0 || iy < 0 || ix >= size_x_ || iy >= stored_size_y_) {
    const size_t zero = codes_.size() - 1;
    return {zero, zero, 0.0};
  }
  const double t = (sign * pose.theta() + std::numbers::pi) * inv_bin_width_;
  const int bin = std::clamp(static_cast<int>(t), 0, spec_.orientation_bins - 1);
  const Bracket& bracket = brackets_[static_cast<size_t>(bin)];
  const size_t cell_start =
      (static_cast<size_t>(iy) * static_cast<size_t>(size_x_) + static_cast<size_t>(ix)) *
      occupied_bins_.size();
  // The reciprocal, then the product: the same weight, bit for bit, as a stored reciprocal.
  return {cell_start + static_cast<size_t>(bracket.plane_lo),
          cell_start + static_cast<size_t>(bracket.plane_hi),
          (t - bracket.pos_lo) * (1.0 / bracket.span)};
}

double DensityFunction::Lookup(const Pose2& pose) const {
  if (codes_.empty()) return 0.0;
  const Location loc = Locate(pose);
  const double v_lo = DecodeDensity(codes_[loc.lo], scale_);
  return v_lo + loc.w_hi * (DecodeDensity(codes_[loc.hi], scale_) - v_lo);
}

void DensityFunction::Lookup(std::span<const Pose2> poses, std::span<double> out) const {
  if (poses.size() != out.size()) throw std::invalid_argument("density lookup: size mismatch");
  if (codes_.empty()) {
    std::fill(out.begin(), out.end(), 0.0);
    return;
  }
  constexpr size_t kChunk = 16;
  Location locations[kChunk];
  for (size_t begin = 0; begin < poses.size(); begin += kChunk) {
    const size_t n = std::min(kChunk, poses.size() - begin);
    for (size_t k = 0; k < n; ++k) locations[k] = Locate(poses[begin + k]);
    for (size_t k = 0; k < n; ++k) {
      const Location& loc = locations[k];
      const double v_lo = DecodeDensity(codes_[loc.lo], scale_);
      out[begin + k] = v_lo + loc.w_hi * (DecodeDensity(codes_[loc.hi], scale_) - v_lo);
    }
  }
}

double DensityFunction::CellMass(int cell_x, int cell_y, int bin) const {
  if (bin < 0 || bin >= spec_.orientation_bins) return 0.0;
  if (mirrored_ && cell_y < 0) {
    cell_y = cell_y == std::numeric_limits<int>::min() ? std::numeric_limits<int>::max() : -cell_y;
    bin = (spec_.orientation_bins - bin) % spec_.orientation_bins;
  }
  const int64_t ix = int64_t{cell_x} - min_ix_;
  const int64_t iy = int64_t{cell_y} - stored_min_iy_;
  if (ix < 0 || iy < 0 || ix >= size_x_ || iy >= stored_size_y_) return 0.0;
  const int p = plane_of_bin_[static_cast<size_t>(bin)];
  if (p < 0) return 0.0;
  const size_t cell =
      static_cast<size_t>(iy) * static_cast<size_t>(size_x_) + static_cast<size_t>(ix);
  return DecodeDensity(codes_[cell * occupied_bins_.size() + static_cast<size_t>(p)], scale_);
}

double DensityFunction::TotalMass() const {
  double total = 0.0;
  for (uint16_t c : codes_) total += DecodeDensity(c, scale_);  // the trailing code is 0
  if (mirrored_) {
    // Every stored row but y = 0 stands for its mirror row too.
    const size_t row0 = static_cast<size_t>(size_x_) * occupied_bins_.size();
    double row0_total = 0.0;
    for (size_t k = 0; k < row0; ++k) row0_total += DecodeDensity(codes_[k], scale_);
    total = 2.0 * total - row0_total;
  }
  return total;
}

size_t DensityFunction::memory_bytes() const {
  return codes_.capacity() * sizeof(uint16_t) +
         (occupied_bins_.capacity() + plane_of_bin_.capacity()) * sizeof(int) +
         brackets_.capacity() * sizeof(Bracket);
}

DensityFunction BuildChainDensity(const std::vector<Module>& modules, const DensityGridSpec& spec,
                                  const DensityBuildOptions& options) {
  ValidateSpec(spec);
  if (modules.empty()) throw std::invalid_argument("chain density: needs at least one module");
  bool identical = true;
  for (const Module& m : modules) identical = identical && m.SameStatesAs(modules.front());
  DenseHistogram h = SingleModule(modules.back(), spec);
  for (size_t i = modules.size() - 1; i-- > 0;) {
    h = identical ? AppendModule(h, modules[i], spec, options) : PrependModule(modules[i], h, spec);
  }
  return Compress(h, spec, options);
}

SectionDensities SectionDensities::Build(const Manipulator& manipulator,
                                         const DensityGridSpec& spec,
                                         const DensityBuildOptions& options) {
  ValidateSpec(spec);
  const int p = manipulator.num_modules();
  std::vector<DensityFunction> after(static_cast<size_t>(std::max(0, p - 1)));
  if (p >= 2) {
    // The section after module p - 2 is the last module alone; each earlier section adds
    // one module to it. With identical modules, adding at the tip equals adding at the base.
    DenseHistogram h = SingleModule(manipulator.module(p - 1), spec);
    after[static_cast<size_t>(p - 2)] = Compress(h, spec, options);
    for (int i = p - 3; i >= 0; --i) {
      h = manipulator.identical_modules()
              ? AppendModule(h, manipulator.module(i + 1), spec, options)
              : PrependModule(manipulator.module(i + 1), h, spec);
      after[static_cast<size_t>(i)] = Compress(h, spec, options);
    }
  }
  return FromParts(spec, ModelFingerprint(manipulator), std::move(after));
}

SectionDensities SectionDensities::FromParts(const DensityGridSpec& spec,
                                             uint64_t model_fingerprint,
                                             std::vector<DensityFunction> after_module) {
  SectionDensities d;
  d.spec_ = spec;
  d.model_fingerprint_ = model_fingerprint;
  d.after_module_ = std::move(after_module);
  return d;
}

size_t SectionDensities::memory_bytes() const {
  size_t bytes = 0;
  for (const DensityFunction& f : after_module_) bytes += f.memory_bytes();
  return bytes;
}

}  // namespace densik
