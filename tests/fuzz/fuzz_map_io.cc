// libFuzzer target: the map_server reader (core/map_io.h) on arbitrary YAML text and PGM bytes.
// The input is the YAML text, a NUL byte, then the PGM bytes (no NUL: YAML only, with an empty
// image). Every malformed input must give FormatError, nothing else; an accepted map must become
// a grid of the image's size, and then take the path of a map a client sends (wire::ToWire, the
// server's ToGrid limits, an ObstacleField for paper-4 and one solve).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>

#include "densik/collision.h"
#include "densik/map_io.h"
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
  const std::string_view pgm =
      nul == std::string_view::npos ? std::string_view() : input.substr(nul + 1);

  std::optional<densik::MapMetadata> meta;
  try {
    meta = densik::ParseMapYaml(yaml, "fuzz.yaml");
  } catch (const densik::FormatError& e) {
    DENSIK_FUZZ_CHECK(std::string_view(e.what()).starts_with("fuzz.yaml: "));
  }
  std::optional<densik::GrayImage> image;
  try {
    image = densik::ParsePgm(pgm, "fuzz.pgm");
  } catch (const densik::FormatError& e) {
    DENSIK_FUZZ_CHECK(std::string_view(e.what()).starts_with("fuzz.pgm: "));
  }
  if (meta) {
    DENSIK_FUZZ_CHECK(!meta->image.empty());
    DENSIK_FUZZ_CHECK(meta->resolution > 0.0 && std::isfinite(meta->resolution));
    DENSIK_FUZZ_CHECK(meta->origin.allFinite() && meta->origin_yaw == 0.0);
    DENSIK_FUZZ_CHECK(0.0 <= meta->free_thresh && meta->free_thresh <= meta->occupied_thresh &&
                      meta->occupied_thresh <= 1.0);
  }
  if (image) {
    DENSIK_FUZZ_CHECK(image->width >= 1 && image->height >= 1);
    DENSIK_FUZZ_CHECK(int64_t{image->width} * image->height <= densik::kMaxImagePixels);
    DENSIK_FUZZ_CHECK(image->pixels.size() == static_cast<size_t>(image->width) * image->height);
    DENSIK_FUZZ_CHECK(image->max_value >= 1 && image->max_value <= 65535);
    for (uint16_t v : image->pixels) DENSIK_FUZZ_CHECK(v <= image->max_value);
  }
  if (!meta || !image) return 0;

  const densik::OccupancyGrid grid = densik::ImageToGrid(*image, *meta);
  DENSIK_FUZZ_CHECK(grid.width() == image->width && grid.height() == image->height);
  // The image's top row is the grid's highest row.
  const size_t top_left = 0;
  const bool top_left_occupied = grid.Occupied(0, grid.height() - 1);
  const double v = image->pixels[top_left];
  const double p = meta->negate ? v / image->max_value : (image->max_value - v) / image->max_value;
  DENSIK_FUZZ_CHECK(top_left_occupied == !(p < meta->free_thresh));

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
