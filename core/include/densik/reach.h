// Conservative reachability of the manipulator's tip sections: which relative poses the
// modules i..P-1 can possibly bring their end to within a tolerance. The search modes prune
// with it, and an exhausted search that pruned only with it proves that no configuration
// exists (the "unreachable" verdict).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <stop_token>
#include <vector>

#include "densik/manipulator.h"
#include "densik/se2.h"

namespace densik {

/// How a ReachTable is built.
struct ReachTableOptions {
  /// Edge of an (x, y) cell, in length units (> 0). Finer cells prune closer to the true
  /// boundary of the reachable set and cost memory as the inverse square.
  double cell_size = 0.05;
  /// The largest tolerance (eq. 15) the table answers for (>= 0). Queries with a smaller
  /// tolerance stay correct (the table is then looser than it could be).
  double tolerance = 0.2;
  /// L^2 of eq. 15 the table answers for (>= 0).
  double length_scale_squared = kDefaultLengthScaleSquared;
  /// Sections with at most this many configurations are enumerated exactly; longer ones are
  /// composed from the next shorter one, which over-approximates by about 0.7 cells per
  /// module.
  int64_t max_enumerated_configurations = 2'000'000;
  /// The tip section indexed by end pose for the meet-in-the-middle match: the longest with
  /// at most this many configurations (0: no index). Short: the search remembers the frames
  /// it has exhausted, which pays off above the index, while every match is checked anew.
  int64_t max_indexed_configurations = 4'096;
};

/// Thrown by ReachTable::Build when a stop was requested on its stop token: no table.
class ReachTableCancelled : public std::runtime_error {
 public:
  ReachTableCancelled() : std::runtime_error("reach table: build cancelled") {}
};

/// For every section start i (the modules i..P-1) a 3-D bitmap over (x, y, theta) of the
/// poses, seen from module i's proximal frame, that some configuration of the section reaches
/// within the tolerance. It is conservative: a pose it calls unreachable is unreachable (the
/// bitmap may call a few poses just outside the boundary reachable). Built once per
/// manipulator; const and thread-safe to query.
class ReachTable {
 public:
  /// A stop requested on `stop` (from any thread) cancels the build: it is checked between
  /// sections and every few thousand configurations or cells within one, so that the build
  /// returns within milliseconds.
  /// @throws std::invalid_argument on invalid options.
  /// @throws ReachTableCancelled when a stop was requested.
  static ReachTable Build(const Manipulator& manipulator, const ReachTableOptions& options = {},
                          std::stop_token stop = {});

  /// Whether the modules first..P-1 may end within tolerance() of `relative`, the target seen
  /// from module `first`'s proximal frame. false means that no configuration does. first ==
  /// P is the empty section: the identity pose only.
  bool MayReach(int first, const Pose2& relative) const {
    const Level& level = levels_[static_cast<size_t>(first)];
    const int ix = FloorToInt(relative.x() * inverse_cell_ + 0.5);
    const int iy = FloorToInt(relative.y() * inverse_cell_ + 0.5);
    if (ix < -level.half || ix > level.half || iy < -level.half || iy > level.half) return false;
    const uint64_t word =
        level.words[static_cast<size_t>(iy + level.half) * static_cast<size_t>(level.side()) +
                    static_cast<size_t>(ix + level.half)];
    return ((word >> ThetaBin(relative.theta())) & 1U) != 0;
  }

  /// The meet-in-the-middle index: every configuration of the modules indexed_first()..P-1
  /// by its end pose. indexed_first() == P when there is no index.
  int indexed_first() const { return index_.first; }
  /// Appends to `out` (up to `max_out` entries) every indexed configuration whose end lies
  /// within `tolerance` (eq. 15 with `length_scale_squared`) of `relative`, the target seen
  /// from module indexed_first()'s proximal frame, as codes for DecodeIndexed. The test runs
  /// in single precision with a margin of 1e-5: callers confirm a match by forward
  /// kinematics (every true match is in `out`; a rare near miss may be too).
  void IndexedMatches(const Pose2& relative, double tolerance, double length_scale_squared,
                      std::vector<uint32_t>& out, size_t max_out) const;
  /// The states of the modules indexed_first()..P-1 of a code, into states[0..).
  void DecodeIndexed(uint32_t code, int* states) const;

  int num_modules() const { return static_cast<int>(levels_.size()) - 1; }
  double tolerance() const { return options_.tolerance; }
  double length_scale_squared() const { return options_.length_scale_squared; }
  const ReachTableOptions& options() const { return options_; }
  /// Number of orientation bins (<= 64, one bit each).
  int theta_bins() const { return bins_; }
  /// Sections enumerated exactly: the modules first_enumerated()..P-1 and shorter.
  int first_enumerated() const { return first_enumerated_; }
  uint64_t model_fingerprint() const { return fingerprint_; }
  size_t memory_bytes() const;
  /// Share of the cells of section `first` that are marked (for the benchmarks).
  double MarkedFraction(int first) const;

 private:
  struct Level {
    int half = 0;  // cell indices run from -half to half on both axes
    std::vector<uint64_t> words;
    int side() const { return 2 * half + 1; }
  };

  // floor(v) for the cell indices; far or non-finite values land outside every level.
  static int FloorToInt(double v) {
    if (!(v > -1e9 && v < 1e9)) return v > 0.0 ? (1 << 30) : -(1 << 30);
    return static_cast<int>(std::floor(v));
  }
  // Bin j holds the angles in [(j - 1/2) w, (j + 1/2) w) modulo 2 pi, w = 2 pi / bins.
  int ThetaBin(double theta) const {
    int bin = FloorToInt(theta * inverse_bin_width_ + 0.5) % bins_;
    return bin < 0 ? bin + bins_ : bin;
  }

  struct SuffixIndex {
    int first = 0;                // first indexed module; P: no index
    std::vector<int> radix;       // states of each indexed module
    double inverse_bucket = 0.0;  // (x, y) buckets
    int half = 0;                 // bucket indices -half..half on both axes
    int theta_buckets = 1;
    double inverse_theta_bucket = 0.0;
    std::vector<uint32_t> offsets;  // bucket b holds entries offsets[b]..offsets[b+1)
    std::vector<float> x, y, theta;
    std::vector<uint32_t> code;
  };
  void BuildIndex(const Manipulator& manipulator, const std::stop_token& stop);

  ReachTableOptions options_;
  SuffixIndex index_;
  double inverse_cell_ = 0.0;
  double inverse_bin_width_ = 0.0;
  int bins_ = 1;
  int first_enumerated_ = 0;
  uint64_t fingerprint_ = 0;
  std::vector<Level> levels_;
};

}  // namespace densik
