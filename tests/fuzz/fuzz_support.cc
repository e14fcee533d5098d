#include "fuzz_support.h"

#include <cmath>
#include <vector>

#include <google/protobuf/stubs/logging.h>
#include "densik/collision.h"
#include "densik/manipulator.h"

namespace densik::fuzz {

wire::RequestLimits FuzzLimits() {
  wire::RequestLimits limits;
  limits.max_grid_cells = int64_t{1} << 16;
  limits.max_batch = 64;
  return limits;
}

server::Engine& FuzzEngine() {
  // Malformed inputs make protobuf log (e.g. "invalid UTF-8" in string fields); the parse
  // result is what counts, and the logging would dominate the iteration time.
  static const bool quiet = (google::protobuf::SetLogHandler(nullptr), true);
  (void)quiet;
  static prometheus::Registry* metrics = new prometheus::Registry();
  static server::Engine* engine = [] {
    auto* e = new server::Engine(FuzzLimits(), size_t{4} << 20, 1, *metrics);
    auto catalog = std::make_unique<server::Catalog>();
    for (int modules : {4, 6}) {
      Manipulator arm = MakePaperManipulator(modules);
      SectionDensities densities = SectionDensities::Build(arm);
      catalog->Add(
          std::make_unique<server::LoadedManipulator>(std::move(arm), std::move(densities)));
    }
    e->Publish(std::move(catalog));
    return e;
  }();
  return *engine;
}

OccupancyGrid KnownGrid(bool outside_occupied) {
  std::vector<uint8_t> cells(12 * 8, 0);
  for (int iy = 2; iy < 6; ++iy) cells[static_cast<size_t>(iy) * 12 + 7] = 1;
  return OccupancyGrid(Eigen::Vector2d(-1.0, -2.0), 0.5, 12, 8, std::move(cells), outside_occupied);
}

Manipulator CacheManipulator() {
  constexpr double kStep = 18.0 * 3.14159265358979323846 / 180.0;
  return Manipulator("fuzz-cache-4", std::vector<Module>(4, MakeRevoluteModule(3, kStep, 0.3)));
}

void CheckResponse(const server::LoadedManipulator& manipulator, const OccupancyGrid* grid,
                   const v1::SolveResponse& response, const std::optional<Pose2>& base) {
  // The arm where the request put its base.
  const Manipulator arm(manipulator.manipulator.name(), manipulator.manipulator.modules(),
                        base.value_or(manipulator.manipulator.base()));
  DENSIK_FUZZ_CHECK(response.states_size() == arm.num_modules());
  DENSIK_FUZZ_CHECK(response.frames_size() == 3 * arm.num_modules());
  std::vector<int> states(response.states().begin(), response.states().end());
  for (int i = 0; i < arm.num_modules(); ++i) {
    DENSIK_FUZZ_CHECK(states[i] >= 0 && states[i] < static_cast<int>(arm.module(i).states.size()));
  }
  DENSIK_FUZZ_CHECK(std::isfinite(response.error()) && response.error() >= 0.0);
  DENSIK_FUZZ_CHECK(response.outcome() != v1::OUTCOME_UNSPECIFIED);
  const int first = grid == nullptr ? -1 : FirstCollidingModule(*grid, arm, states);
  DENSIK_FUZZ_CHECK(response.collision_free() == (first < 0));
  DENSIK_FUZZ_CHECK(response.first_colliding_module() == first);
  DENSIK_FUZZ_CHECK(!response.converged() || response.collision_free());
}

}  // namespace densik::fuzz
