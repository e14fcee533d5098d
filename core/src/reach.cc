#include "densik/reach.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <utility>

namespace densik {

namespace {

// Points within this many cells (or bins) of a cell boundary count as lying in both cells:
// poses computed in floating point must not fall out of the cell their exact value is in.
constexpr double kSlack = 1e-9;

uint64_t BinMask(int bins) { return bins >= 64 ? ~uint64_t{0} : (uint64_t{1} << bins) - 1; }

// Bit j moves to bit (j + k) mod bins.
uint64_t Rotate(uint64_t word, int k, int bins) {
  k %= bins;
  if (k < 0) k += bins;
  if (k == 0) return word;
  return ((word << k) | (word >> (bins - k))) & BinMask(bins);
}

// The orientation bins: a multiple of the smallest count that makes every state's rotation a
// whole number of bins (then composing sections shifts the bins exactly), as many as fit in
// 64 bits; 64 when no count up to 64 does (shifts then smear over two bins).
int ChooseBins(const Manipulator& manipulator, bool* whole_shifts) {
  for (int n = 1; n <= 64; ++n) {
    bool whole = true;
    for (const Module& module : manipulator.modules()) {
      for (const ModuleState& state : module.states) {
        const double bins = state.transform.theta() * n / (2.0 * std::numbers::pi);
        if (std::abs(bins - std::round(bins)) > 1e-9) whole = false;
      }
    }
    if (whole) {
      *whole_shifts = true;
      return n * (64 / n);
    }
  }
  *whole_shifts = false;
  return 64;
}

// A square bitmap of (x, y) cells, each a word of orientation bits: cell (ix, iy) covers
// [ix - 1/2, ix + 1/2] x [iy - 1/2, iy + 1/2] cells around the section's proximal frame.
struct Bitmap {
  int half = 0;
  std::vector<uint64_t> words;

  explicit Bitmap(int half_cells)
      : half(half_cells), words(static_cast<size_t>(side()) * static_cast<size_t>(side()), 0) {}
  int side() const { return 2 * half + 1; }
  uint64_t& at(int ix, int iy) {
    return words[static_cast<size_t>(iy + half) * static_cast<size_t>(side()) +
                 static_cast<size_t>(ix + half)];
  }
  uint64_t get(int ix, int iy) const {
    if (ix < -half || ix > half || iy < -half || iy > half) return 0;
    return words[static_cast<size_t>(iy + half) * static_cast<size_t>(side()) +
                 static_cast<size_t>(ix + half)];
  }
};

void ThrowIfStopped(const std::stop_token& stop) {
  if (stop.stop_requested()) throw ReachTableCancelled();
}

// The cells (along one axis) whose closed extent meets [lo, hi], in cell units.
int FirstCell(double lo) { return static_cast<int>(std::ceil(lo - 0.5 - kSlack)); }
int LastCell(double hi) { return static_cast<int>(std::floor(hi + 0.5 + kSlack)); }

// Every configuration of the modules first..P-1, by depth-first enumeration in lexicographic
// order of the states (module `first` most significant): visit(end) gets the section's end
// pose, seen from module first's proximal frame. The k-th visit is the configuration whose
// code (the mixed-radix number of its states) is k. The empty section (first == P) has one
// configuration: the identity. Checks `stop` every 2^14 configurations.
template <typename Visit>
void ForEachConfiguration(const Manipulator& manipulator, int first, const std::stop_token& stop,
                          Visit&& visit) {
  const int p = manipulator.num_modules();
  if (first == p) {
    visit(Pose2());
    return;
  }
  const int m = p - first;
  std::vector<Pose2> frames(static_cast<size_t>(m + 1));  // frames[0]: the identity
  std::vector<int> state(static_cast<size_t>(m), 0);
  uint32_t visits = 0;
  int depth = 0;  // module first + depth is being chosen
  while (depth >= 0) {
    const size_t d = static_cast<size_t>(depth);
    const Module& module = manipulator.module(first + depth);
    if (state[d] >= static_cast<int>(module.states.size())) {
      state[d] = 0;
      --depth;
      if (depth >= 0) ++state[static_cast<size_t>(depth)];
      continue;
    }
    frames[d + 1] = frames[d] * module.states[static_cast<size_t>(state[d])].transform;
    if (depth == m - 1) {
      visit(static_cast<const Pose2&>(frames[d + 1]));
      if ((++visits & 0x3FFF) == 0) ThrowIfStopped(stop);
      ++state[d];
    } else {
      ++depth;
    }
  }
}

class Builder {
 public:
  Builder(const Manipulator& manipulator, const ReachTableOptions& options, int bins,
          bool whole_shifts, std::stop_token stop)
      : manipulator_(manipulator),
        cell_(options.cell_size),
        inverse_cell_(1.0 / options.cell_size),
        bins_(bins),
        bin_width_(2.0 * std::numbers::pi / bins),
        whole_shifts_(whole_shifts),
        stop_(std::move(stop)) {}

  int HalfFor(double reach) const { return static_cast<int>(std::ceil(reach * inverse_cell_)) + 1; }

  // Marks every (cell, bin) whose closed extent holds the pose.
  void Mark(Bitmap& map, const Pose2& pose) const {
    const double cx = pose.x() * inverse_cell_, cy = pose.y() * inverse_cell_;
    const double t = pose.theta() / bin_width_;
    uint64_t bits = 0;
    for (int j = FirstCell(t); j <= LastCell(t); ++j) bits |= Rotate(1, j, bins_);
    for (int iy = FirstCell(cy); iy <= LastCell(cy); ++iy) {
      for (int ix = FirstCell(cx); ix <= LastCell(cx); ++ix) {
        if (ix >= -map.half && ix <= map.half && iy >= -map.half && iy <= map.half) {
          map.at(ix, iy) |= bits;
        }
      }
    }
  }

  // Marks the end pose of every configuration of the modules first..P-1.
  void Enumerate(int first, Bitmap& map) const {
    ForEachConfiguration(manipulator_, first, stop_,
                         [this, &map](const Pose2& end) { Mark(map, end); });
  }

  // The section first..P-1 from the section first+1..P-1 (`next`): a cell is marked when the
  // preimage of its extent under some state of module `first` meets a marked cell of `next`.
  void Compose(int first, const Bitmap& next, Bitmap& map) const {
    const Module& module = manipulator_.module(first);
    struct StateShift {
      double tx, ty, cos, sin, reach;  // transform, and half the preimage's bounding box
      int shift;
      bool smeared;
    };
    std::vector<StateShift> shifts;
    for (const ModuleState& state : module.states) {
      const double c = state.transform.cos_theta(), s = state.transform.sin_theta();
      const double bins = state.transform.theta() / bin_width_;
      const int shift =
          whole_shifts_ ? static_cast<int>(std::lround(bins)) : static_cast<int>(std::floor(bins));
      shifts.push_back({state.transform.x() * inverse_cell_, state.transform.y() * inverse_cell_, c,
                        s, 0.5 * (std::abs(c) + std::abs(s)), shift, !whole_shifts_});
    }
    for (int iy = -map.half; iy <= map.half; ++iy) {
      ThrowIfStopped(stop_);
      for (int ix = -map.half; ix <= map.half; ++ix) {
        uint64_t word = 0;
        for (const StateShift& st : shifts) {
          const double dx = ix - st.tx, dy = iy - st.ty;
          const double px = st.cos * dx + st.sin * dy;
          const double py = -st.sin * dx + st.cos * dy;
          uint64_t gathered = 0;
          const int x0 = std::max(FirstCell(px - st.reach), -next.half);
          const int x1 = std::min(LastCell(px + st.reach), next.half);
          const int y0 = std::max(FirstCell(py - st.reach), -next.half);
          const int y1 = std::min(LastCell(py + st.reach), next.half);
          for (int y = y0; y <= y1; ++y) {
            for (int x = x0; x <= x1; ++x) gathered |= next.get(x, y);
          }
          if (gathered == 0) continue;
          word |= Rotate(gathered, st.shift, bins_);
          if (st.smeared) word |= Rotate(gathered, st.shift + 1, bins_);
        }
        map.at(ix, iy) = word;
      }
    }
  }

  // Every (cell, bin) within the tolerance (eq. 15, between the closed extents) of a marked
  // one: then the query is one bit at the target's own cell.
  Bitmap Dilate(const Bitmap& exact, double tolerance, double length_scale_squared) const {
    const int reach_cells = static_cast<int>(std::ceil(tolerance * inverse_cell_)) + 1;
    Bitmap out(exact.half + reach_cells);
    const double tol2 = tolerance * tolerance * (1.0 + 1e-9) + 1e-18;
    struct Offset {
      int dx, dy, radius;  // radius: orientation bins either side; >= bins_: every bin
    };
    std::vector<Offset> offsets;
    for (int dy = -reach_cells; dy <= reach_cells; ++dy) {
      for (int dx = -reach_cells; dx <= reach_cells; ++dx) {
        const double gx = std::max(0, std::abs(dx) - 1) * cell_;
        const double gy = std::max(0, std::abs(dy) - 1) * cell_;
        const double d2 = gx * gx + gy * gy;
        if (d2 > tol2) continue;
        int radius = bins_;
        if (length_scale_squared > 0.0) {
          const double room = std::sqrt(std::max(0.0, tol2 - d2) / length_scale_squared);
          const double r = 1.0 + std::floor(room / bin_width_ + kSlack);
          if (r < bins_) radius = static_cast<int>(r);
        }
        if (2 * radius + 1 >= bins_) radius = bins_;
        offsets.push_back({dx, dy, radius});
      }
    }
    // Offsets by orientation radius, smallest first: the orientation-dilated words of radius r
    // grow from those of radius r - 1 by two rotations, in one buffer.
    std::stable_sort(offsets.begin(), offsets.end(),
                     [](const Offset& a, const Offset& b) { return a.radius < b.radius; });
    const uint64_t all = BinMask(bins_);
    std::vector<uint64_t> dilated = exact.words;
    int radius = 0;
    const int side = exact.side();
    for (const Offset& o : offsets) {
      ThrowIfStopped(stop_);
      if (o.radius >= bins_) {
        if (radius < bins_) {
          for (uint64_t& w : dilated) w = w != 0 ? all : 0;
          radius = bins_;
        }
      } else {
        for (; radius < o.radius; ++radius) {
          for (size_t k = 0; k < dilated.size(); ++k) {
            const uint64_t w = exact.words[k];
            dilated[k] |= Rotate(w, radius + 1, bins_) | Rotate(w, -(radius + 1), bins_);
          }
        }
      }
      // out(ix, iy) |= dilated(ix + dx, iy + dy), over the source cells that exist.
      for (int sy = -exact.half; sy <= exact.half; ++sy) {
        uint64_t* row = &out.at(-exact.half - o.dx, sy - o.dy);
        const uint64_t* src =
            &dilated[static_cast<size_t>(sy + exact.half) * static_cast<size_t>(side)];
        for (int k = 0; k < side; ++k) row[k] |= src[k];
      }
    }
    return out;
  }

 private:
  const Manipulator& manipulator_;
  double cell_;
  double inverse_cell_;
  int bins_;
  double bin_width_;
  bool whole_shifts_;
  std::stop_token stop_;
};

// @throws std::invalid_argument as ReachTable::Build documents.
void ValidateOptions(const ReachTableOptions& options) {
  if (!(options.cell_size > 0.0) || !std::isfinite(options.cell_size)) {
    throw std::invalid_argument("reach table: cell_size must be positive and finite");
  }
  if (!(options.tolerance >= 0.0) || !std::isfinite(options.tolerance)) {
    throw std::invalid_argument("reach table: tolerance must be finite and >= 0");
  }
  if (!(options.length_scale_squared >= 0.0) || !std::isfinite(options.length_scale_squared)) {
    throw std::invalid_argument("reach table: length_scale_squared must be finite and >= 0");
  }
  if (options.max_indexed_configurations < 0 || options.max_indexed_configurations > (1 << 30)) {
    throw std::invalid_argument("reach table: max_indexed_configurations must be in [0, 2^30]");
  }
  if (options.max_enumerated_configurations < 1) {
    throw std::invalid_argument("reach table: max_enumerated_configurations must be >= 1");
  }
}

// suffix_reach[i]: the reach of modules i..P-1 (0 for i = P).
std::vector<double> SuffixReach(const Manipulator& manipulator) {
  const int p = manipulator.num_modules();
  std::vector<double> suffix_reach(static_cast<size_t>(p + 1), 0.0);
  for (int i = p - 1; i >= 0; --i) {
    suffix_reach[static_cast<size_t>(i)] =
        suffix_reach[static_cast<size_t>(i + 1)] + manipulator.module(i).Reach();
  }
  return suffix_reach;
}

// The first module of the longest tail section with at most `max_configurations`
// configurations (P when not even the last module alone fits), and its number of
// configurations.
std::pair<int, int64_t> FirstModuleWithin(const Manipulator& manipulator,
                                          int64_t max_configurations) {
  int first = manipulator.num_modules();
  int64_t configurations = 1;
  for (int i = first - 1; i >= 0; --i) {
    const int64_t states = static_cast<int64_t>(manipulator.module(i).states.size());
    if (configurations > max_configurations / states) break;
    configurations *= states;
    first = i;
  }
  return {first, configurations};
}

}  // namespace

ReachTable ReachTable::Build(const Manipulator& manipulator, const ReachTableOptions& options,
                             std::stop_token stop) {
  ValidateOptions(options);
  const int p = manipulator.num_modules();
  const std::vector<double> suffix_reach = SuffixReach(manipulator);
  const double largest = suffix_reach[0] + options.tolerance;
  if (largest * (1.0 / options.cell_size) > 20000.0) {
    throw std::invalid_argument("reach table: the manipulator spans too many cells of this size");
  }

  ReachTable table;
  table.options_ = options;
  table.inverse_cell_ = 1.0 / options.cell_size;
  bool whole_shifts = false;
  table.bins_ = ChooseBins(manipulator, &whole_shifts);
  table.inverse_bin_width_ = table.bins_ / (2.0 * std::numbers::pi);
  table.fingerprint_ = ModelFingerprint(manipulator);
  table.levels_.resize(static_cast<size_t>(p + 1));

  // Sections short enough are enumerated exactly; the rest are composed one module at a time.
  table.first_enumerated_ =
      FirstModuleWithin(manipulator, options.max_enumerated_configurations).first;

  ThrowIfStopped(stop);
  const Builder builder(manipulator, options, table.bins_, whole_shifts, stop);
  Bitmap next(0);
  for (int i = p; i >= 0; --i) {
    ThrowIfStopped(stop);
    Bitmap exact(builder.HalfFor(suffix_reach[static_cast<size_t>(i)]));
    if (i >= table.first_enumerated_) {
      builder.Enumerate(i, exact);
    } else {
      builder.Compose(i, next, exact);
    }
    Bitmap dilated = builder.Dilate(exact, options.tolerance, options.length_scale_squared);
    Level& level = table.levels_[static_cast<size_t>(i)];
    level.half = dilated.half;
    level.words = std::move(dilated.words);
    next = std::move(exact);
  }
  table.BuildIndex(manipulator, stop);
  ThrowIfStopped(stop);
  return table;
}

void ReachTable::BuildIndex(const Manipulator& manipulator, const std::stop_token& stop) {
  const int p = manipulator.num_modules();
  SuffixIndex& index = index_;
  index = SuffixIndex{};
  const auto [first, configurations] =
      FirstModuleWithin(manipulator, options_.max_indexed_configurations);
  index.first = first;
  if (index.first == p) return;
  double reach = 0.0;
  for (int i = index.first; i < p; ++i) {
    index.radix.push_back(static_cast<int>(manipulator.module(i).states.size()));
    reach += manipulator.module(i).Reach();
  }
  // Buckets about a tolerance wide: a query visits a few of them on each axis.
  const double bucket = std::max(0.1, options_.tolerance);
  index.inverse_bucket = 1.0 / bucket;
  index.half = static_cast<int>(std::ceil(reach / bucket)) + 1;
  index.theta_buckets = 32;
  index.inverse_theta_bucket = index.theta_buckets / (2.0 * std::numbers::pi);
  const size_t side = static_cast<size_t>(2 * index.half + 1);
  const size_t buckets = side * side * static_cast<size_t>(index.theta_buckets);

  // Every configuration's end pose, ends[k] that of code k (the mixed-radix number of its
  // states, the first indexed module most significant).
  const size_t n = static_cast<size_t>(configurations);
  std::vector<Pose2> ends;
  ends.reserve(n);
  ForEachConfiguration(manipulator, index.first, stop,
                       [&ends](const Pose2& end) { ends.push_back(end); });
  auto bucket_of = [&index, side](const Pose2& pose) {
    const int bx = std::clamp(static_cast<int>(std::floor(pose.x() * index.inverse_bucket + 0.5)),
                              -index.half, index.half);
    const int by = std::clamp(static_cast<int>(std::floor(pose.y() * index.inverse_bucket + 0.5)),
                              -index.half, index.half);
    int bt = static_cast<int>(
                 std::floor((pose.theta() + std::numbers::pi) * index.inverse_theta_bucket)) %
             index.theta_buckets;
    if (bt < 0) bt += index.theta_buckets;
    return (static_cast<size_t>(by + index.half) * side + static_cast<size_t>(bx + index.half)) *
               static_cast<size_t>(index.theta_buckets) +
           static_cast<size_t>(bt);
  };
  index.offsets.assign(buckets + 1, 0);
  for (const Pose2& e : ends) ++index.offsets[bucket_of(e) + 1];
  for (size_t b = 0; b < buckets; ++b) index.offsets[b + 1] += index.offsets[b];
  std::vector<uint32_t> fill(index.offsets.begin(), index.offsets.end() - 1);
  index.x.resize(n);
  index.y.resize(n);
  index.theta.resize(n);
  index.code.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const size_t slot = fill[bucket_of(ends[k])]++;
    index.x[slot] = static_cast<float>(ends[k].x());
    index.y[slot] = static_cast<float>(ends[k].y());
    index.theta[slot] = static_cast<float>(ends[k].theta());
    index.code[slot] = static_cast<uint32_t>(k);
  }
}

void ReachTable::IndexedMatches(const Pose2& relative, double tolerance,
                                double length_scale_squared, std::vector<uint32_t>& out,
                                size_t max_out) const {
  const SuffixIndex& index = index_;
  if (index.first == num_modules()) return;
  const double margin = 1e-5;
  const double reach = tolerance + margin;
  const int side = 2 * index.half + 1;
  const int x0 =
      std::max(-index.half,
               static_cast<int>(std::floor((relative.x() - reach) * index.inverse_bucket + 0.5)));
  const int x1 =
      std::min(index.half,
               static_cast<int>(std::floor((relative.x() + reach) * index.inverse_bucket + 0.5)));
  const int y0 =
      std::max(-index.half,
               static_cast<int>(std::floor((relative.y() - reach) * index.inverse_bucket + 0.5)));
  const int y1 =
      std::min(index.half,
               static_cast<int>(std::floor((relative.y() + reach) * index.inverse_bucket + 0.5)));
  if (x0 > x1 || y0 > y1) return;
  // Orientation buckets within reach / L of the target's orientation (all without L).
  int t0 = 0, t1 = index.theta_buckets - 1;
  if (length_scale_squared > 0.0) {
    const double dt = reach / std::sqrt(length_scale_squared);
    if (2.0 * dt < 2.0 * std::numbers::pi - 2.0 / index.inverse_theta_bucket) {
      t0 = static_cast<int>(
          std::floor((relative.theta() - dt + std::numbers::pi) * index.inverse_theta_bucket));
      t1 = static_cast<int>(
          std::floor((relative.theta() + dt + std::numbers::pi) * index.inverse_theta_bucket));
    }
  }
  const float tx = static_cast<float>(relative.x()), ty = static_cast<float>(relative.y());
  const double limit = reach * reach;
  for (int by = y0; by <= y1; ++by) {
    for (int bx = x0; bx <= x1; ++bx) {
      const size_t cell = static_cast<size_t>(by + index.half) * static_cast<size_t>(side) +
                          static_cast<size_t>(bx + index.half);
      for (int t = t0; t <= t1; ++t) {
        int bt = t % index.theta_buckets;
        if (bt < 0) bt += index.theta_buckets;
        const size_t b = cell * static_cast<size_t>(index.theta_buckets) + static_cast<size_t>(bt);
        for (uint32_t k = index.offsets[b]; k < index.offsets[b + 1]; ++k) {
          const double dx = index.x[k] - tx, dy = index.y[k] - ty;
          const double d2 = dx * dx + dy * dy;
          if (d2 > limit) continue;
          const double dtheta = WrapAngle(index.theta[k] - relative.theta());
          if (d2 + length_scale_squared * dtheta * dtheta > limit) continue;
          out.push_back(index.code[k]);
          if (out.size() >= max_out) return;
        }
      }
    }
  }
}

void ReachTable::DecodeIndexed(uint32_t code, int* states) const {
  for (size_t k = index_.radix.size(); k-- > 0;) {
    const uint32_t radix = static_cast<uint32_t>(index_.radix[k]);
    states[k] = static_cast<int>(code % radix);
    code /= radix;
  }
}

size_t ReachTable::memory_bytes() const {
  size_t bytes = 0;
  for (const Level& level : levels_) bytes += level.words.size() * sizeof(uint64_t);
  bytes += index_.offsets.size() * sizeof(uint32_t) + index_.code.size() * sizeof(uint32_t) +
           (index_.x.size() + index_.y.size() + index_.theta.size()) * sizeof(float);
  return bytes;
}

double ReachTable::MarkedFraction(int first) const {
  const Level& level = levels_.at(static_cast<size_t>(first));
  size_t marked = 0;
  for (const uint64_t w : level.words) marked += static_cast<size_t>(std::popcount(w));
  return static_cast<double>(marked) / (static_cast<double>(level.words.size()) * bins_);
}

}  // namespace densik
