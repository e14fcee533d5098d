// Obstacle strength from the sectors A, B and C around a candidate module state (paper
// section 5, eqs. 11-12).
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "densik/manipulator.h"
#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik {

/// Which sectors count towards the obstacle strength (the paper's variants, eqs. 11a-c).
enum class Avoidance {
  kNone,  ///< Obstacle-free search (eq. 10); obstacles are still checked for the verdict.
  kA,     ///< Sector A only.
  kAB,    ///< Sectors A and B.
  kABC,   ///< Sectors A, B and C.
};

/// Weights (p1, p2, p3) of eq. 11.
struct SectorWeights {
  double a = 1e10;
  double b = 10.0;
  double c = 1.0;
};

/// Geometry of the sectors.
///
/// - A: the cells under the candidate module's own body, sampled at one point per map cell of
///   body length (about ten cells for a unit module on a 0.1 grid).
/// - B: a cross of cells (centre plus `b_arm` cells each way) at every distal end module i + 1
///   can reach from the candidate state: the immediate vicinity of the next module.
/// - C: a cross of `c_arm` cells each way at every distal end module i + 2 can reach: about two
///   module lengths ahead.
/// Arms are in world length units and rounded to whole map cells (at least one).
struct SectorSpec {
  double b_arm = 0.1;
  double c_arm = 0.2;
};

/// Cells of each sector for one candidate state, with multiplicity (crosses may overlap).
struct SectorCells {
  std::vector<Eigen::Vector2i> a, b, c;
};

/// Occupied-cell counts of each sector.
struct SectorCounts {
  int a = 0;
  int b = 0;
  int c = 0;
};

/// An obstacle grid prepared for one manipulator: the sector sample points of every module
/// state (in the module's proximal frame) and per-cell counts of the occupied cells in each
/// cross pattern, so that a sector query costs one read per sample point. Immutable after
/// construction and safe to share between threads.
class ObstacleField {
 public:
  /// @throws std::invalid_argument on a negative arm.
  ObstacleField(const Manipulator& manipulator, OccupancyGrid grid, const SectorSpec& spec = {});

  const OccupancyGrid& grid() const { return grid_; }
  /// Modules of the manipulator the field was prepared for.
  int num_modules() const { return static_cast<int>(points_.size()); }
  int b_arm_cells() const { return b_arm_cells_; }
  int c_arm_cells() const { return c_arm_cells_; }

  /// Occupied-cell counts of the sectors of module `module` in state `state`, its proximal
  /// frame at `frame` (world). Sectors not selected by `avoidance` are left at zero.
  SectorCounts Count(int module, int state, const Pose2& frame, Avoidance avoidance) const;

  /// The cells the sectors query (for tests and drawing).
  SectorCells Cells(int module, int state, const Pose2& frame) const;

  /// Sample points of one state's sectors in the module's proximal frame.
  struct StatePoints {
    std::vector<Eigen::Vector2d> a, b, c;
  };
  const StatePoints& Points(int module, int state) const {
    return points_[static_cast<size_t>(module)][static_cast<size_t>(state)];
  }

 private:
  // Count of occupied cells in the cross of `arm` cells centred on each cell of the grid
  // padded by `arm` on every side.
  struct CrossCounts {
    int arm = 0;
    int padded_width = 0;
    int padded_height = 0;
    uint16_t outside = 0;  // value beyond the padding
    std::vector<uint16_t> counts;
  };
  CrossCounts MakeCrossCounts(int arm) const;
  int CrossAt(const CrossCounts& cross, const Eigen::Vector2d& world) const;
  Eigen::Vector2i Cell(const Eigen::Vector2d& world) const;

  OccupancyGrid grid_;
  int b_arm_cells_;
  int c_arm_cells_;
  CrossCounts cross_b_;
  CrossCounts cross_c_;
  std::vector<std::vector<StatePoints>> points_;  // [module][state]
};

/// Obstacle strength k_o of eq. 11 for the sector counts and the variant.
double ObstacleStrength(const SectorCounts& counts, const SectorWeights& weights,
                        Avoidance avoidance);

/// Obstacle density factor K_o of eq. 12: 1 / k_o, or 1 when k_o is zero.
inline double ObstacleFactor(double strength) { return strength > 0.0 ? 1.0 / strength : 1.0; }

}  // namespace densik
