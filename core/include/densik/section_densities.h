// The density functions of a manipulator's sections and their build by sequential
// convolution on SE(2) (paper section 2, eqs. 4-7).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "densik/density_function.h"
#include "densik/manipulator.h"

namespace densik {

/// Version of the density build algorithm and storage. Bumped whenever a change could make
/// a stored density differ from a fresh build, so that caches keyed on it are rebuilt.
inline constexpr int kDensityBuildVersion = 3;  // 2: cell-major codes; 3: mirrored halves

/// Options of the density build.
struct DensityBuildOptions {
  /// Worker threads for the convolution; 0 means one per hardware thread.
  int threads = 0;
  /// Store the mirror-symmetric functions of chains of mirror-symmetric modules by half (see
  /// DensityFunction::mirrored()); off only to compare with the full functions.
  bool fold_mirror_symmetry = true;
};

/// The density functions the greedy search needs: for each module i but the last, the density
/// of the section of modules after it (rho_{i+1,P} of the paper, eq. 10).
///
/// Manipulators of identical modules are built by the iterative convolution (eq. 7): the
/// section of n modules is the section of n - 1 modules convolved with one module. Others are
/// built by the general sequential convolution (eq. 6), adding module i + 1 at the base of the
/// section after it. Both push the mass of every cell to where each module state moves it and
/// split it bilinearly among the nearest cells, which conserves mass exactly up to rounding.
class SectionDensities {
 public:
  SectionDensities() = default;

  /// @throws std::invalid_argument on a bad grid spec.
  static SectionDensities Build(const Manipulator& manipulator, const DensityGridSpec& spec = {},
                                const DensityBuildOptions& options = {});

  /// Density of modules i + 1 .. P - 1 (0-based), i in [0, P - 2].
  const DensityFunction& AfterModule(int i) const { return after_module_[static_cast<size_t>(i)]; }
  int num_modules() const { return static_cast<int>(after_module_.size()) + 1; }
  /// ModelFingerprint of the manipulator the densities were built for.
  uint64_t model_fingerprint() const { return model_fingerprint_; }
  const DensityGridSpec& spec() const { return spec_; }
  size_t memory_bytes() const;

  /// Assembles from already built densities (deserialization). `after_module[i]` is the density
  /// of modules i + 1 .. P - 1.
  static SectionDensities FromParts(const DensityGridSpec& spec, uint64_t model_fingerprint,
                                    std::vector<DensityFunction> after_module);

 private:
  DensityGridSpec spec_;
  uint64_t model_fingerprint_ = 0;
  std::vector<DensityFunction> after_module_;
};

/// Density of a single chain (all of `modules`, base first), built by sequential convolution.
/// Exposed for tests and tools; the solver uses SectionDensities.
DensityFunction BuildChainDensity(const std::vector<Module>& modules,
                                  const DensityGridSpec& spec = {},
                                  const DensityBuildOptions& options = {});

}  // namespace densik
