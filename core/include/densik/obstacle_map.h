// Two-dimensional occupancy grids (paper section 4).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include <Eigen/Core>

namespace densik {

/// An occupancy grid: `width` x `height` square cells of edge `resolution`; cell (0, 0) has
/// its lower-left corner at `origin` and the grid's axes are the world's rotated by `yaw`
/// (map_server's origin yaw): a world point p has grid coordinates
/// u = R(-yaw) (p - origin) / resolution, and cell (ix, iy) covers [ix, ix + 1) x [iy, iy + 1)
/// of u.
/// A cell is occupied when its byte is non-zero. Space outside the grid is free unless
/// `outside_occupied` is set. Immutable after construction.
class OccupancyGrid {
 public:
  /// An empty grid (no cell; everything free).
  OccupancyGrid() = default;

  /// @param cells row-major, index = ix + iy * width; 0 = free, anything else occupied.
  /// @throws std::invalid_argument when the resolution is not positive and finite, the origin
  ///         or yaw not finite, or cells.size() != width * height.
  OccupancyGrid(Eigen::Vector2d origin, double resolution, int width, int height,
                std::vector<uint8_t> cells, bool outside_occupied = false, double yaw = 0.0);

  const Eigen::Vector2d& origin() const { return origin_; }
  double resolution() const { return resolution_; }
  int width() const { return width_; }
  int height() const { return height_; }
  bool outside_occupied() const { return outside_occupied_; }
  /// Rotation of the grid's axes about `origin`, radians.
  double yaw() const { return yaw_; }
  /// cos(yaw) and sin(yaw), a value within 1e-15 of 0 taken as 0 (and its partner as +-1), so
  /// that a yaw of a multiple of pi/2 permutes cells exactly.
  double cos_yaw() const { return cos_yaw_; }
  double sin_yaw() const { return sin_yaw_; }
  /// Grid coordinates (in cells) of a world point: R(-yaw) (p - origin) / resolution.
  Eigen::Vector2d GridCoordinates(const Eigen::Vector2d& p) const {
    const Eigen::Vector2d d = p - origin_;
    if (yaw_ == 0.0) return d / resolution_;
    return Eigen::Vector2d(cos_yaw_ * d.x() + sin_yaw_ * d.y(),
                           -sin_yaw_ * d.x() + cos_yaw_ * d.y()) /
           resolution_;
  }
  /// Cell bytes normalized to 0 (free) and 1 (occupied), row-major.
  const std::vector<uint8_t>& cells() const { return cells_; }

  /// Whether cell (ix, iy) is occupied; cells outside the grid follow `outside_occupied`.
  bool Occupied(int ix, int iy) const {
    if (ix < 0 || iy < 0 || ix >= width_ || iy >= height_) return outside_occupied_;
    return cells_[static_cast<size_t>(iy) * static_cast<size_t>(width_) + ix] != 0;
  }
  /// Whether the cell containing a world point is occupied.
  bool OccupiedAt(const Eigen::Vector2d& p) const;
  /// The (ix, iy) of the cell containing a world point (may lie outside the grid; saturated to
  /// the int range far from it).
  Eigen::Vector2i CellOf(const Eigen::Vector2d& p) const;
  /// World position of a cell's centre.
  Eigen::Vector2d CellCenter(int ix, int iy) const;
  /// Number of occupied cells.
  int64_t CountOccupied() const;
  /// The same grid with `outside_occupied` set as given.
  OccupancyGrid WithOutsideOccupied(bool outside_occupied) const {
    OccupancyGrid copy = *this;
    copy.outside_occupied_ = outside_occupied;
    return copy;
  }

 private:
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double resolution_ = 1.0;
  int width_ = 0;
  int height_ = 0;
  bool outside_occupied_ = false;
  double yaw_ = 0.0;
  double cos_yaw_ = 1.0;
  double sin_yaw_ = 0.0;
  std::vector<uint8_t> cells_;
};

/// The canonical byte encoding of a grid's content, which map ids (SHA-256, computed by the
/// server and the client) hash: the tag "densik.v1.OccupancyGrid\n", origin x, origin y and
/// resolution as IEEE-754 doubles (little-endian, -0 written as +0), width and height as
/// little-endian uint32, then one byte per cell normalized to 0 (free) or 1 (occupied),
/// row-major, then the yaw as a double only when it is not 0 (so that the ids of unrotated
/// grids stay what they were). outside_occupied is not part of it (a per-request option).
std::vector<uint8_t> CanonicalGridBytes(double origin_x, double origin_y, double resolution,
                                        uint32_t width, uint32_t height,
                                        std::span<const uint8_t> cells, double yaw = 0.0);
/// @copydoc CanonicalGridBytes
std::vector<uint8_t> CanonicalGridBytes(const OccupancyGrid& grid);

/// A disc obstacle.
struct Circle {
  Eigen::Vector2d center;
  double radius = 0.0;
};

/// Rasterizes discs onto a grid: a cell is occupied when its centre lies inside a disc.
/// @throws std::invalid_argument as the OccupancyGrid constructor.
OccupancyGrid RasterizeCircles(std::span<const Circle> circles, Eigen::Vector2d origin,
                               double resolution, int width, int height);

/// Parameters of a random circle field, as in the paper's experiment.
struct CircleFieldSpec {
  int min_circles = 8;
  int max_circles = 15;
  double min_radius = 0.3;
  double max_radius = 1.0;
  Eigen::Vector2d min_center{0.0, -1.0};
  Eigen::Vector2d max_center{18.0, 12.0};
  /// No disc comes closer than this to the keep-out point (the manipulator base).
  double keep_out_clearance = 0.2;
  Eigen::Vector2d keep_out_point = Eigen::Vector2d::Zero();
};

/// Draws a random circle field; the same seed gives the same field on every platform.
std::vector<Circle> RandomCircleField(uint64_t seed, const CircleFieldSpec& spec = {});

}  // namespace densik
