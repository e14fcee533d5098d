#include "densik/section_densities.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>
#include <thread>

#include "density_grid.h"

namespace densik {

namespace {

using internal::BinWidth;
using internal::ValidateSpec;

constexpr double kPi = std::numbers::pi;
using Split = internal::Split<int>;
inline Split SplitCoordinate(double u) { return internal::SplitCoordinate<int>(u); }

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
  // Makes `storage` the plane of a bin, zeroed; it keeps its capacity when that is enough.
  void AdoptPlane(int bin, std::vector<double> storage) {
    storage.assign(plane_size(), 0.0);
    planes_[static_cast<size_t>(bin)] = std::move(storage);
  }
  // The storage of every written plane, leaving the histogram empty.
  std::vector<std::vector<double>> ReleasePlanes() {
    std::vector<std::vector<double>> released;
    for (std::vector<double>& p : planes_) {
      if (!p.empty()) released.push_back(std::move(p));
      p = {};
    }
    return released;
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

  // The largest distance from the origin, in cells, of a cell holding mass.
  double SupportRadius() const {
    int64_t largest = 0;
    for (const std::vector<double>& p : planes_) {
      if (p.empty()) continue;
      for (int iy = -half_; iy <= half_; ++iy) {
        const double* row = p.data() + static_cast<size_t>(iy + half_) * width_;
        for (int ix = -half_; ix <= half_; ++ix) {
          if (row[ix + half_] != 0.0) largest = std::max<int64_t>(largest, ix * ix + iy * iy);
        }
      }
    }
    return std::sqrt(static_cast<double>(largest));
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

// Runs build_plane(b) for every bin b, on the build's threads. Each call writes only its own
// output plane, so the result does not depend on the thread count.
template <typename BuildPlane>
void ForEachBinInParallel(int bins, const DensityBuildOptions& options, BuildPlane build_plane) {
  std::atomic<int> next_bin{0};
  auto worker = [&] {
    for (int b = next_bin++; b < bins; b = next_bin++) build_plane(b);
  };
  const int threads = std::min(ThreadCount(options), bins);
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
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

  ForEachBinInParallel(bins, options, build_plane);
  return out;
}

// Plane storage handed from a histogram that is no longer needed to the next one. Each step
// of the general convolution would otherwise fault in and free a histogram's worth of fresh
// pages; storage is reserved for the largest plane of the chain so that it is never regrown.
class PlaneRecycler {
 public:
  explicit PlaneRecycler(size_t largest_plane) : largest_plane_(largest_plane) {}

  std::vector<double> Take() {
    if (spare_.empty()) {
      std::vector<double> fresh;
      fresh.reserve(largest_plane_);
      return fresh;
    }
    std::vector<double> storage = std::move(spare_.back());
    spare_.pop_back();
    return storage;
  }
  void Return(DenseHistogram&& h) {
    for (std::vector<double>& p : h.ReleasePlanes()) spare_.push_back(std::move(p));
  }

 private:
  size_t largest_plane_;
  std::vector<std::vector<double>> spare_;
};

// Cells of the largest histogram plane of a chain: the box of every module's reach.
size_t LargestPlaneCells(const std::vector<Module>& modules, const DensityGridSpec& spec) {
  size_t half = 0;
  for (const Module& m : modules) half += static_cast<size_t>(ModuleReachCells(m, spec));
  return (2 * half + 1) * (2 * half + 1);
}

// How one state turns the mass of one input plane: the output bins below and above its new
// orientation, with their weights (zero for a bin the mass does not reach).
struct PlaneTurn {
  std::array<int, 2> bin;
  std::array<double, 2> weight;
};

// rho_out = rho_module * rho_in: the module added at the base of the chain (eq. 6 for modules
// that differ). Each cell's centre is moved by the state's full transform and its mass split
// among the nearest cells and bins. Output planes are built in parallel, each visiting the
// states, input planes and cells in the same order as a single thread would, so every cell
// receives the same additions in the same order whatever the thread count.
DenseHistogram PrependModule(const Module& module, const DenseHistogram& in,
                             const DensityGridSpec& spec, const DensityBuildOptions& options,
                             PlaneRecycler* recycler) {
  const int bins = in.bins();
  // A state moves a cell by at most the module's reach, so the output box only needs to hold
  // the disc of the input's support grown by it (plus one cell for the bilinear split); the
  // box of in.half() would hold the input's box instead, and its margin grows every step.
  const int out_half =
      static_cast<int>(std::ceil(in.SupportRadius() + CellCoordinate(module.Reach(), spec))) + 1;
  DenseHistogram out(out_half, bins);
  const double bin_width = BinWidth(spec);
  const int half = in.half();
  const int in_width = in.width();
  const int out_width = out.width();

  std::vector<bool> empty(static_cast<size_t>(bins));
  for (int b = 0; b < bins; ++b) empty[static_cast<size_t>(b)] = in.PlaneEmpty(b);
  // turns[s * bins + b]: where state s turns input plane b.
  std::vector<PlaneTurn> turns;
  for (const ModuleState& state : module.states) {
    const double turn_bins = state.transform.theta() / bin_width;
    for (int b = 0; b < bins; ++b) {
      const Split st = SplitCoordinate(b + turn_bins);
      turns.push_back(
          {{out.Wrap(st.whole), out.Wrap(st.whole + 1)}, {1.0 - st.fraction, st.fraction}});
    }
  }

  // The planes the states turn mass into, allocated here since threads may not share the
  // recycler.
  std::vector<bool> reached(static_cast<size_t>(bins));
  for (size_t i = 0; i < turns.size(); ++i) {
    if (empty[i % static_cast<size_t>(bins)]) continue;
    for (int ct = 0; ct < 2; ++ct) {
      if (turns[i].weight[ct] != 0.0) reached[static_cast<size_t>(turns[i].bin[ct])] = true;
    }
  }
  for (int b = 0; b < bins; ++b) {
    if (reached[static_cast<size_t>(b)]) out.AdoptPlane(b, recycler->Take());
  }

  auto build_plane = [&](int out_bin) {
    double* dst = nullptr;
    for (size_t s = 0; s < module.states.size(); ++s) {
      const Pose2& t = module.states[s].transform;
      const double ox = CellCoordinate(t.x(), spec);
      const double oy = CellCoordinate(t.y(), spec);
      for (int b = 0; b < bins; ++b) {
        if (empty[static_cast<size_t>(b)]) continue;
        const PlaneTurn& turn = turns[s * static_cast<size_t>(bins) + static_cast<size_t>(b)];
        std::array<double, 2> wt{};
        for (int ct = 0; ct < 2; ++ct) {
          if (turn.bin[ct] == out_bin) wt[ct] = turn.weight[ct];
        }
        if (wt[0] == 0.0 && wt[1] == 0.0) continue;
        if (dst == nullptr) dst = out.plane(out_bin);
        const double* src = in.plane(b);
        for (int iy = -half; iy <= half; ++iy) {
          const double* src_row = src + static_cast<size_t>(iy + half) * in_width;
          for (int ix = -half; ix <= half; ++ix) {
            const double mass = src_row[ix + half];
            if (mass == 0.0) continue;
            const Split sx = SplitCoordinate(ox + t.cos_theta() * ix - t.sin_theta() * iy);
            const Split sy = SplitCoordinate(oy + t.sin_theta() * ix + t.cos_theta() * iy);
            const int hi_x = sx.whole + (sx.fraction > 0.0 ? 1 : 0);
            const int hi_y = sy.whole + (sy.fraction > 0.0 ? 1 : 0);
            if (sx.whole < -out_half || hi_x > out_half || sy.whole < -out_half ||
                hi_y > out_half) {
              throw std::logic_error("density build: mass pushed outside the histogram box");
            }
            double* corner =
                dst + static_cast<size_t>(sy.whole + out_half) * out_width + (sx.whole + out_half);
            for (int ct = 0; ct < 2; ++ct) {
              if (wt[ct] == 0.0) continue;
              for (int cy = 0; cy < 2; ++cy) {
                const double wy = cy ? sy.fraction : 1.0 - sy.fraction;
                if (wy == 0.0) continue;
                for (int cx = 0; cx < 2; ++cx) {
                  const double wx = cx ? sx.fraction : 1.0 - sx.fraction;
                  if (wx == 0.0) continue;
                  corner[static_cast<size_t>(cy) * out_width + cx] += mass * wt[ct] * wy * wx;
                }
              }
            }
          }
        }
      }
    }
  };
  ForEachBinInParallel(bins, options, build_plane);
  return out;
}

DensityFunction Compress(const DenseHistogram& h, const DensityGridSpec& spec,
                         const DensityBuildOptions& options) {
  return DensityFunction::FromPlanes(spec, -h.half(), -h.half(), h.width(), h.width(),
                                     h.PlanePointers(), options.fold_mirror_symmetry);
}

}  // namespace

DensityFunction BuildChainDensity(const std::vector<Module>& modules, const DensityGridSpec& spec,
                                  const DensityBuildOptions& options) {
  ValidateSpec(spec);
  if (modules.empty()) throw std::invalid_argument("chain density: needs at least one module");
  bool identical = true;
  for (const Module& m : modules) identical = identical && m.SameStatesAs(modules.front());
  DenseHistogram h = SingleModule(modules.back(), spec);
  PlaneRecycler recycler(LargestPlaneCells(modules, spec));
  for (size_t i = modules.size() - 1; i-- > 0;) {
    if (identical) {
      h = AppendModule(h, modules[i], spec, options);
    } else {
      DenseHistogram next = PrependModule(modules[i], h, spec, options, &recycler);
      if (i > 0) recycler.Return(std::move(h));  // the last step frees it instead
      h = std::move(next);
    }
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
    PlaneRecycler recycler(LargestPlaneCells(manipulator.modules(), spec));
    for (int i = p - 3; i >= 0; --i) {
      if (manipulator.identical_modules()) {
        h = AppendModule(h, manipulator.module(i + 1), spec, options);
      } else {
        DenseHistogram next = PrependModule(manipulator.module(i + 1), h, spec, options, &recycler);
        // The last step frees the input instead, before its output is compressed.
        if (i > 0) recycler.Return(std::move(h));
        h = std::move(next);
      }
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
