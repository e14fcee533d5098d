#include "densik/density_function.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

#include "density_grid.h"

namespace densik {

using internal::BinWidth;
using internal::ValidateSpec;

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

namespace {

// The values FromPlanes reads: one pointer per orientation bin to size_x * size_y values
// (row-major), nullptr for an empty plane.
struct PlaneValues {
  const std::vector<const double*>& planes;
  int size_x;
  double operator()(int b, int ix, int iy) const {
    const double* p = planes[static_cast<size_t>(b)];
    return p == nullptr ? 0.0 : p[static_cast<size_t>(iy) * size_x + ix];
  }
};

// The smallest box of cells holding every nonzero value, in the planes' own indices.
struct CellBox {
  int lo_x, hi_x, lo_y, hi_y;
};

// The bins that hold mass, ascending, widening *box to hold all of it.
std::vector<int> OccupiedBins(const PlaneValues& value, int bins, int size_y, CellBox* box) {
  std::vector<int> occupied;
  for (int b = 0; b < bins; ++b) {
    if (value.planes[static_cast<size_t>(b)] == nullptr) continue;  // most bins of a comb
    bool any = false;
    for (int iy = 0; iy < size_y; ++iy) {
      for (int ix = 0; ix < value.size_x; ++ix) {
        if (value(b, ix, iy) != 0.0) {
          any = true;
          box->lo_x = std::min(box->lo_x, ix);
          box->hi_x = std::max(box->hi_x, ix);
          box->lo_y = std::min(box->lo_y, iy);
          box->hi_y = std::max(box->hi_y, iy);
        }
      }
    }
    if (any) occupied.push_back(b);
  }
  return occupied;
}

double LargestValue(const PlaneValues& value, const std::vector<int>& occupied, int size_y) {
  double largest = 0.0;
  for (int b : occupied) {
    for (int iy = 0; iy < size_y; ++iy) {
      for (int ix = 0; ix < value.size_x; ++ix) largest = std::max(largest, value(b, ix, iy));
    }
  }
  return largest;
}

// Bin b mirrors to bin (bins - b) mod bins (DensityGridSpec).
int MirrorBin(int b, int bins) { return (bins - b) % bins; }

// Whether rho(x, y, theta) = rho(x, -y, -theta) over the box of absolute rows min_y..max_y
// (symmetric about y = 0 first of all), up to `tolerance`. The planes' row 0 is absolute row
// `planes_min_iy`.
bool MirrorSymmetric(const PlaneValues& value, const std::vector<int>& occupied, int bins,
                     const CellBox& box, int min_y, int max_y, int planes_min_iy,
                     double tolerance) {
  if (min_y != -max_y) return false;
  for (int b : occupied) {
    if (!std::binary_search(occupied.begin(), occupied.end(), MirrorBin(b, bins))) return false;
  }
  auto local_row = [planes_min_iy](int y) { return y - planes_min_iy; };
  for (int b : occupied) {
    for (int y = min_y; y <= 0; ++y) {
      for (int ix = box.lo_x; ix <= box.hi_x; ++ix) {
        if (std::abs(value(b, ix, local_row(y)) - value(MirrorBin(b, bins), ix, local_row(-y))) >
            tolerance) {
          return false;
        }
      }
    }
  }
  return true;
}

}  // namespace

DensityFunction DensityFunction::FromPlanes(const DensityGridSpec& spec, int min_ix, int min_iy,
                                            int size_x, int size_y,
                                            const std::vector<const double*>& planes,
                                            bool fold_mirror_symmetry) {
  const int bins = spec.orientation_bins;
  const PlaneValues value{planes, size_x};
  DensityFunction f;
  f.spec_ = spec;
  f.inv_cell_size_ = 1.0 / spec.cell_size;
  f.inv_bin_width_ = 1.0 / BinWidth(spec);
  f.plane_of_bin_.assign(static_cast<size_t>(bins), -1);

  // Keep the bins that hold mass, and the smallest box holding all of it.
  CellBox box{size_x, -1, size_y, -1};
  f.occupied_bins_ = OccupiedBins(value, bins, size_y, &box);
  if (f.occupied_bins_.empty()) return f;
  f.min_ix_ = min_ix + box.lo_x;
  f.min_iy_ = min_iy + box.lo_y;
  f.size_x_ = box.hi_x - box.lo_x + 1;
  f.size_y_ = box.hi_y - box.lo_y + 1;
  f.scale_ = LargestValue(value, f.occupied_bins_, size_y);

  // Mirror symmetry: a chain whose states come in mirror pairs (x, y, theta) and
  // (x, -y, -theta), as a revolute module's do, has rho(x, y, theta) = rho(x, -y, -theta).
  // Then only the cells at y >= 0 are stored, each the mean of the two mirror cells: half the
  // memory a solve reads at random. Rounding in the convolution leaves mirror cells unequal in
  // the last bits only; far below the 2^-11 precision of a code.
  const bool mirrored =
      fold_mirror_symmetry && MirrorSymmetric(value, f.occupied_bins_, bins, box, f.min_iy_,
                                              f.min_iy_ + f.size_y_ - 1, min_iy, 1e-9 * f.scale_);
  f.mirrored_ = mirrored;
  f.stored_min_iy_ = mirrored ? 0 : f.min_iy_;
  f.stored_size_y_ = mirrored ? (f.size_y_ + 1) / 2 : f.size_y_;

  // The stored rows, each cell the mean of the two mirror cells when mirrored.
  const size_t out_plane = static_cast<size_t>(f.size_x_) * static_cast<size_t>(f.stored_size_y_);
  const size_t num_planes = f.occupied_bins_.size();
  // A cell at absolute row y, the planes' own index of row y.
  auto local_row = [min_iy](int y) { return y - min_iy; };
  f.codes_.assign(out_plane * num_planes + 1, 0);
  for (size_t p = 0; p < num_planes; ++p) {
    const int b = f.occupied_bins_[p];
    for (int row = 0; row < f.stored_size_y_; ++row) {
      const int y = f.stored_min_iy_ + row;
      for (int ix = 0; ix < f.size_x_; ++ix) {
        double v = value(b, ix + box.lo_x, local_row(y));
        if (mirrored) {
          v = 0.5 * (v + value(MirrorBin(b, bins), ix + box.lo_x, local_row(-y)));
        }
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

}  // namespace densik
