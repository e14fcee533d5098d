// libFuzzer target: the map_server reader (io/map_file.h) on arbitrary YAML text and image bytes
// (PGM or PNG). The input is the YAML text, a NUL byte, then the image bytes (no NUL: YAML only,
// with an empty image). Every malformed input must give FileError, nothing else; an accepted map
// must become a grid of the image's size, and then take the path of a map a client sends
// (wire::ToWire, the server's ToGrid limits, an ObstacleField for paper-4 and one solve).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "densik/collision.h"
#include "densik/io/map_file.h"
#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  densik::fuzz::FuzzEngine();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const size_t nul = input.find('\0');
  const std::string_view yaml = input.substr(0, nul);
  const std::string_view pixels =
      nul == std::string_view::npos ? std::string_view() : input.substr(nul + 1);

  std::optional<densik::io::MapYaml> meta;
  try {
    meta = densik::io::ParseMapYaml(yaml, "fuzz.yaml");
  } catch (const densik::io::FileError& e) {
    DENSIK_FUZZ_CHECK(e.where().file == "fuzz.yaml");
  }
  std::optional<densik::io::MapImage> image;
  try {
    image = densik::io::DecodeMapImage(pixels, "fuzz.img");
  } catch (const densik::io::FileError& e) {
    DENSIK_FUZZ_CHECK(std::string_view(e.what()).starts_with("fuzz.img: "));
  }
  if (meta) {
    DENSIK_FUZZ_CHECK(!meta->image.empty());
    DENSIK_FUZZ_CHECK(meta->resolution > 0.0 && std::isfinite(meta->resolution));
    DENSIK_FUZZ_CHECK(meta->origin.allFinite() && std::isfinite(meta->yaw));
    DENSIK_FUZZ_CHECK(0.0 <= meta->free_thresh && meta->free_thresh <= meta->occupied_thresh &&
                      meta->occupied_thresh <= 1.0);
  }
  if (image) {
    DENSIK_FUZZ_CHECK(image->width >= 1 && image->height >= 1);
    DENSIK_FUZZ_CHECK(int64_t{image->width} * image->height <= densik::io::kMaxMapImagePixels);
    DENSIK_FUZZ_CHECK(image->channels >= 1 && image->channels <= 4);
    DENSIK_FUZZ_CHECK(image->samples.size() ==
                      static_cast<size_t>(image->width) * image->height * image->channels);
    DENSIK_FUZZ_CHECK(image->max_value >= 1 && image->max_value <= 65535);
    for (uint16_t v : image->samples) DENSIK_FUZZ_CHECK(v <= image->max_value);
  }
  if (!meta || !image) return 0;

  const densik::OccupancyGrid grid = densik::io::MapToGrid(*image, *meta);
  DENSIK_FUZZ_CHECK(grid.width() == image->width && grid.height() == image->height);
  DENSIK_FUZZ_CHECK(grid.yaw() == meta->yaw);
  // The image's top row is the grid's highest row, and a cell is free only where map_server
  // publishes 0.
  const std::vector<int8_t> values = densik::io::MapServerCells(*image, *meta);
  DENSIK_FUZZ_CHECK(grid.Occupied(0, grid.height() - 1) ==
                    (values[static_cast<size_t>(grid.height() - 1) * grid.width()] != 0));

  // The path of a map file that densik-cli sends to the server.
  densik::server::Engine& engine = densik::fuzz::FuzzEngine();
  densik::OccupancyGrid received;
  const grpc::Status s =
      densik::wire::ToGrid(densik::wire::ToWire(grid), "grid", engine.limits(), false, &received);
  if (!s.ok()) {
    DENSIK_FUZZ_CHECK(s.error_code() == grpc::StatusCode::INVALID_ARGUMENT ||
                      s.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED);
    return 0;
  }
  DENSIK_FUZZ_CHECK(received.cells() == grid.cells());
  const densik::server::LoadedManipulator& arm = *engine.catalog()->Find("");
  const densik::ObstacleField field(arm.manipulator, received);
  const Eigen::Vector2d centre = received.CellCenter(received.width() / 2, received.height() / 2);
  if (!centre.allFinite()) return 0;
  const densik::Solution solution =
      arm.solver.Solve(densik::Pose2(centre.x(), centre.y(), 0.0), &field, {});
  DENSIK_FUZZ_CHECK(static_cast<int>(solution.states.size()) == arm.manipulator.num_modules());
  DENSIK_FUZZ_CHECK(solution.collision_free ==
                    (densik::FirstCollidingModule(received, arm.manipulator, solution.states) < 0));
  return 0;
}
