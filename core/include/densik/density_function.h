// A workspace density function (paper section 2): a 3-D histogram over (x, y, theta) counting
// how many configurations of a chain of modules put its distal end in each cell; its storage,
// encoding and lookup.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "densik/large_pages.h"
#include "densik/se2.h"

namespace densik {

/// Discretization of a density function.
struct DensityGridSpec {
  double cell_size = 0.1;     ///< Edge of an (x, y) cell, in length units (> 0).
  int orientation_bins = 60;  ///< Number of orientation bins over [-pi, pi) (>= 1).
};

/// The density function of one chain of modules, relative to the chain's base frame.
///
/// Cell (ix, iy) is centred on (ix * cell_size, iy * cell_size); orientation bin b is centred
/// on -pi + b * 2pi / orientation_bins. Only the orientation bins that hold mass are stored:
/// a chain of 18-degree joints reaches every third 6-degree bin only (the "orientation comb"),
/// and a lookup between two such bins interpolates between the nearest bins that hold mass
/// instead of reading the empty bin. A function symmetric under the mirror image about the x
/// axis, rho(x, y, theta) = rho(x, -y, -theta) (a chain of revolute modules), stores the cells
/// at y >= 0 only (mirrored()). Immutable after construction; lookups are thread-safe.
class DensityFunction {
 public:
  DensityFunction() = default;

  /// Density at a pose in the chain's base frame: the nearest (x, y) cell, linearly
  /// interpolated in orientation between the nearest occupied bins. Zero outside the support.
  double Lookup(const Pose2& pose) const;
  /// Lookup of several poses at once: out[k] = Lookup(poses[k]). Faster than one by one, since
  /// the memory reads of all poses are issued before any is used.
  /// @throws std::invalid_argument when the spans differ in size.
  void Lookup(std::span<const Pose2> poses, std::span<double> out) const;

  /// Mass stored in one cell; zero outside the stored box or in an empty bin.
  double CellMass(int ix, int iy, int bin) const;
  /// Sum of all cells: the number of configurations of the chain (up to rounding).
  double TotalMass() const;

  const DensityGridSpec& spec() const { return spec_; }
  /// Box of the support: cells min_ix .. min_ix + size_x - 1 (likewise y). Symmetric about
  /// y = 0 when mirrored().
  int min_ix() const { return min_ix_; }
  int min_iy() const { return min_iy_; }
  int size_x() const { return size_x_; }
  int size_y() const { return size_y_; }
  /// Whether only the rows y >= 0 of the box are stored, a row y < 0 read as the mirror image
  /// of row -y: bin b of it as bin (orientation_bins - b) mod orientation_bins of row -y.
  bool mirrored() const { return mirrored_; }
  /// Orientation bins that hold mass, ascending.
  const std::vector<int>& occupied_bins() const { return occupied_bins_; }
  /// Bytes of heap memory held.
  size_t memory_bytes() const;
  /// The stored values cell by cell, cells row-major over the stored rows (the whole box, or
  /// its rows y >= 0 when mirrored()), each cell holding one value
  /// per occupied bin in the order of occupied_bins(), as 16-bit codes of value / scale() (see
  /// DecodeDensity). Cell-major: the two bins a lookup interpolates between sit side by side in
  /// memory, so that a lookup costs one cache miss instead of two.
  std::span<const uint16_t> codes() const { return codes_; }
  /// The largest value stored; codes are relative to it.
  double scale() const { return scale_; }

  /// Builds from a full histogram. Internal use and deserialization.
  /// @param dense values indexed [(bin * size_y + iy) * size_x + ix] over the box given.
  /// @param fold_mirror_symmetry store half when the values are mirror-symmetric (see
  ///        mirrored()), up to a relative 1e-9 of the largest value.
  static DensityFunction FromDense(const DensityGridSpec& spec, int min_ix, int min_iy, int size_x,
                                   int size_y, const std::vector<double>& dense,
                                   bool fold_mirror_symmetry = true);
  /// Rebuilds a function from what codes(), scale(), occupied_bins(), mirrored() and the box
  /// accessors returned (deserialization), without re-encoding.
  /// @throws std::invalid_argument when the parts are inconsistent (sizes, bins out of range
  ///         or unsorted, a missing trailing zero code, a non-finite or negative scale, a
  ///         mirrored function whose box or bins are not symmetric).
  static DensityFunction FromCodes(const DensityGridSpec& spec, int min_ix, int min_iy, int size_x,
                                   int size_y, std::vector<int> occupied_bins, double scale,
                                   std::span<const uint16_t> codes, bool mirrored = false);
  /// As FromDense, over one pointer per orientation bin to size_x * size_y values (row-major);
  /// nullptr is an empty plane. Internal use.
  static DensityFunction FromPlanes(const DensityGridSpec& spec, int min_ix, int min_iy, int size_x,
                                    int size_y, const std::vector<const double*>& planes,
                                    bool fold_mirror_symmetry = true);

 private:
  // Fills plane_of_bin_ and brackets_ from occupied_bins_ and the box.
  void BuildOrientationTables();
  // For a continuous bin coordinate t in [b, b + 1): the planes (indices into occupied_bins_)
  // of the nearest occupied bins at or below b and at or above b + 1 (circularly), and the
  // interpolation weight of the upper one, w = (t - pos_lo) * (1 / span). 16 bytes, not 32: a
  // solve reads the brackets of every density function it looks up, from memory when the
  // caches are cold, and at 16 bytes the bins five candidates fall in share half the lines.
  struct Bracket {
    int32_t plane_lo = 0;
    int32_t plane_hi = 0;
    int32_t pos_lo = 0;  // may be negative: the bracket wraps around -pi
    int32_t span = 1;    // bins from pos_lo to the upper occupied bin
  };
  // Where a lookup reads: two value offsets and the weight of the second, or no cell.
  // No member initializers: arrays of these live on the hot path uninitialized.
  struct Location {
    size_t lo;
    size_t hi;
    double w_hi;  // 0 when outside: then lo and hi point at a zero code
  };
  Location Locate(const Pose2& pose) const;

  DensityGridSpec spec_;
  double inv_cell_size_ = 10.0;
  double inv_bin_width_ = 0.0;
  int min_ix_ = 0;
  int min_iy_ = 0;
  int size_x_ = 0;
  int size_y_ = 0;
  bool mirrored_ = false;
  // The rows stored: the box's, or its rows 0 .. max when mirrored.
  int stored_min_iy_ = 0;
  int stored_size_y_ = 0;
  std::vector<int> occupied_bins_;
  std::vector<int> plane_of_bin_;  // -1 for an empty bin
  std::vector<Bracket> brackets_;  // per orientation bin
  double scale_ = 0.0;
  // Codes, plus one trailing zero code that lookups outside the box read. On huge pages: a
  // solve reads them at random, one cache line per lookup.
  std::vector<uint16_t, LargePageAllocator<uint16_t>> codes_;
};

/// Stored values are 16-bit floating-point codes of value / scale: 6 exponent bits (62 octaves
/// below the scale; smaller values read as zero) and 10 mantissa bits, a relative precision of
/// 2^-11. Half the memory of float32 keeps the density functions of paper-17 (9 MiB) within
/// the cache levels that a solve's dependent reads go to. Code 0 is exactly zero.
uint16_t EncodeDensity(double value, double scale);
/// Inverse of EncodeDensity (up to its rounding).
inline double DecodeDensity(uint16_t code, double scale) {
  const uint32_t bits = (static_cast<uint32_t>(code) << 13) + (uint32_t{64} << 23);
  const double v = std::bit_cast<float>(bits) * scale;
  return code != 0 ? v : 0.0;
}

}  // namespace densik
