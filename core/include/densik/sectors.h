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
/// - C: a cross of `c_arm` cells each way at the distal end of module i + 2 for each state of
///   module i + 1 with module i + 2 in the same state: points spread over the arc about two
///   module lengths ahead (sampling all state pairs costs five times more and converged less).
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
  int num_modules() const { return static_cast<int>(data_of_module_.size()); }
  /// States of module `module`.
  int num_states(int module) const { return static_cast<int>(Data(module).states.size()); }
  int b_arm_cells() const { return b_arm_cells_; }
  /// Bytes of heap memory held (for caches bounded in bytes).
  size_t memory_bytes() const;
  /// Cells by which a field pads the grid on every side for `spec` at `resolution` (its
  /// count grids hold (width + 2 pad + 2) x (height + 2 pad + 2) cells).
  /// @throws std::invalid_argument on a negative or non-finite arm.
  static int PadCells(const SectorSpec& spec, double resolution);
  int c_arm_cells() const { return c_arm_cells_; }

  /// Occupied-cell counts of the sectors of module `module` in state `state`, its proximal
  /// frame at `frame` (world). Sectors not selected by `avoidance` are left at zero.
  SectorCounts Count(int module, int state, const Pose2& frame, Avoidance avoidance) const;

  /// The cells the sectors query, with multiplicity (for tests and drawing).
  SectorCells Cells(int module, int state, const Pose2& frame) const;

  /// Exact verdict (collision.h's edge rule) on the body of module `module` in state `state`
  /// with its proximal frame at `frame`. Bodies far from every occupied cell are cleared by a
  /// distance map without tracing their cells.
  bool BodyCollides(int module, int state, const Pose2& frame) const;

  /// Whether no occupied cell lies within `radius_cells` (+ 1) of the cell holding the world
  /// point `centre`: then nothing within `radius_cells` cells of it collides. False outside the
  /// grid. One read of a distance map.
  bool Clear(const Eigen::Vector2d& centre, double radius_cells) const;
  /// The radius in cells below which Clear(centre, radius) holds; 0 outside the grid.
  double ClearRadiusCells(const Eigen::Vector2d& centre) const;

  /// Sample points of one state's sectors in the module's proximal frame (length units).
  struct StatePoints {
    std::vector<Eigen::Vector2d> a, b, c;
    bool operator==(const StatePoints&) const = default;
  };
  const StatePoints& Points(int module, int state) const {
    return Data(module).states[static_cast<size_t>(state)].points;
  }

 private:
  // Per cell of the grid padded by `pad_` cells on every side: the number of occupied cells
  // in the cross of `arm` cells each way centred on it (arm 0: the cell itself), inside a
  // further ring of one cell that holds the value of everything beyond the padding. Row
  // stride padded_width_ + 2.
  using CountGrid = std::vector<uint16_t>;
  struct StateData {
    StatePoints points;
    std::vector<Eigen::Vector2d> body;
    Eigen::Vector2d body_centre = Eigen::Vector2d::Zero();  // bounding-circle centre, local
    double body_radius_cells = 0.0;
    // Per variant (A, AB, ABC): a circle holding every cell the variant's sectors read, as a
    // centre (local) and a radius in cells that includes the crosses' arms, so that a Count
    // far from every occupied cell is answered by one read of the distance map.
    Eigen::Vector2d sectors_centre[3] = {Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                         Eigen::Vector2d::Zero()};
    double sectors_radius_cells[3] = {0.0, 0.0, 0.0};
    // Ranges of this state's A, B and C points in ModuleData::x / y.
    uint32_t a_begin = 0, b_begin = 0, c_begin = 0, c_end = 0;
    bool operator==(const StateData&) const = default;
  };
  struct ModuleData {
    std::vector<StateData> states;
    // Every sample point of every state, in map-cell units, structure of arrays: state by
    // state, each state's A points, then its B points, then its C points, so that a variant
    // transforms one contiguous run.
    std::vector<double> x, y;
    bool operator==(const ModuleData&) const = default;
  };
  const ModuleData& Data(int module) const {
    return module_data_[data_of_module_[static_cast<size_t>(module)]];
  }

  CountGrid MakeCountGrid(int arm) const;
  // The data of module i's states (with its successors' B and C points), laid out.
  ModuleData MakeModuleData(const Manipulator& manipulator, int i) const;
  StateData MakeStateData(const Manipulator& manipulator, int i, const ModuleState& state) const;
  void SetSectorCircles(StateData& data) const;
  void MakeClearance();
  // A world point in the grid's cell units: R(-yaw) (p - origin) / resolution.
  Eigen::Vector2d ToCells(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d d = p - grid_.origin();
    if (grid_.yaw() == 0.0) return d * inv_resolution_;
    return Eigen::Vector2d(cos_yaw_ * d.x() + sin_yaw_ * d.y(),
                           cos_yaw_ * d.y() - sin_yaw_ * d.x()) *
           inv_resolution_;
  }

  OccupancyGrid grid_;
  double inv_resolution_;
  double cos_yaw_;
  double sin_yaw_;
  int b_arm_cells_;
  int c_arm_cells_;
  int pad_;
  int padded_width_;
  int padded_height_;
  CountGrid occupied_;
  CountGrid cross_b_;
  CountGrid cross_c_;
  // Chebyshev distance, in cells, from each cell to the nearest occupied cell (or occupied
  // outside), saturated.
  std::vector<uint16_t> clearance_;
  // The distinct module data and, per module, its index in module_data_. A chain of equal
  // modules (paper-17's) has three distinct ones: the last two modules have no C points, the
  // last no B points either. Sharing them keeps a solve's reads of sample points and state
  // data within a few kilobytes: with one copy per module, an ABC solve on cold caches read
  // 770 lines from memory, with the copies shared 540 (docs/BENCHMARKS.md section 2).
  std::vector<ModuleData> module_data_;
  std::vector<uint32_t> data_of_module_;
};

/// Obstacle strength k_o of eq. 11 for the sector counts and the variant.
double ObstacleStrength(const SectorCounts& counts, const SectorWeights& weights,
                        Avoidance avoidance);

/// Obstacle density factor K_o of eq. 12: 1 / k_o, or 1 when k_o is zero.
inline double ObstacleFactor(double strength) { return strength > 0.0 ? 1.0 / strength : 1.0; }

}  // namespace densik
