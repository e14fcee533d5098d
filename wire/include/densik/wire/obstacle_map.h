// The obstacles a client sends: free space, or a wire grid with its map id computed once, sent
// by id or inline (densik::ObstacleMap).
#pragma once

#include <memory>
#include <string>

#include "densik/obstacle_map.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

/// How an ObstacleMap travels.
enum class MapTransfer {
  kById,    ///< Its map_id; uploaded on MAP_NOT_FOUND. Cheapest for maps used more than once.
  kInline,  ///< The whole grid in every request (prepared by the server per request).
};

/// Obstacles for a request: free space, or a grid with its digest computed once. Cheap to
/// copy (the grid is shared).
class ObstacleMap {
 public:
  /// Free space.
  ObstacleMap() = default;
  /// @param grid a core grid (its outside_occupied is not part of the map: see SolveSettings).
  explicit ObstacleMap(const OccupancyGrid& grid, MapTransfer transfer = MapTransfer::kById);
  /// @param grid a wire grid (cells: 0 free, anything else occupied).
  explicit ObstacleMap(v1::OccupancyGrid grid, MapTransfer transfer = MapTransfer::kById);

  bool free_space() const { return grid_ == nullptr; }
  MapTransfer transfer() const { return transfer_; }
  /// The map_id (64 hexadecimal digits); empty for free space.
  const std::string& id() const { return id_; }
  /// The wire grid. @pre !free_space().
  const v1::OccupancyGrid& grid() const { return *grid_; }
  /// The same map sent the other way.
  ObstacleMap WithTransfer(MapTransfer transfer) const;

 private:
  std::shared_ptr<const v1::OccupancyGrid> grid_;
  std::string id_;
  MapTransfer transfer_ = MapTransfer::kById;
};

}  // namespace densik::wire
