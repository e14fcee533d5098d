#include "grid_source.h"

#include <stdexcept>

namespace densik::tools {

OccupancyGrid CircleFieldGrid(int circles, uint64_t seed) {
  if (circles < 0) throw std::invalid_argument("circle count must be >= 0");
  CircleFieldSpec spec;
  spec.min_circles = circles;
  spec.max_circles = circles;
  const std::vector<Circle> field =
      circles == 0 ? std::vector<Circle>{} : RandomCircleField(seed, spec);
  return RasterizeCircles(field, {kFieldOriginX, kFieldOriginY}, kFieldResolution, kFieldWidth,
                          kFieldHeight);
}

std::vector<Pose2> PaperTargets() {
  constexpr int kNx = 20, kNy = 14, kNtheta = 30;
  std::vector<Pose2> targets;
  targets.reserve(kNx * kNy * kNtheta);
  for (int i = 0; i < kNx; ++i) {
    for (int j = 0; j < kNy; ++j) {
      for (int k = 0; k < kNtheta; ++k) {
        targets.emplace_back(18.0 * i / (kNx - 1), 12.0 * j / (kNy - 1),
                             -internal::kPi + 2.0 * internal::kPi * k / kNtheta);
      }
    }
  }
  return targets;
}

std::vector<Pose2> FreeTargets(const std::vector<Pose2>& targets, const OccupancyGrid& grid) {
  std::vector<Pose2> free;
  free.reserve(targets.size());
  for (const Pose2& t : targets) {
    if (!grid.OccupiedAt(t.translation())) free.push_back(t);
  }
  return free;
}

}  // namespace densik::tools
