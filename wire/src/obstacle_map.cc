#include "densik/wire/obstacle_map.h"

#include <utility>

#include "densik/wire/digest.h"
#include "densik/wire/geometry.h"

namespace densik::wire {

ObstacleMap::ObstacleMap(const OccupancyGrid& grid, MapTransfer transfer)
    : ObstacleMap(ToWire(grid), transfer) {}

ObstacleMap::ObstacleMap(v1::OccupancyGrid grid, MapTransfer transfer)
    : grid_(std::make_shared<const v1::OccupancyGrid>(std::move(grid))),
      id_(GridDigestHex(*grid_)),
      transfer_(transfer) {}

ObstacleMap ObstacleMap::WithTransfer(MapTransfer transfer) const {
  ObstacleMap copy = *this;
  copy.transfer_ = transfer;
  return copy;
}

}  // namespace densik::wire
