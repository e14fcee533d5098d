// ROS map_server maps (a YAML file naming a PGM or PNG image), read with Nav2 map_io's rules.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "densik/io/file_error.h"
#include "densik/obstacle_map.h"

namespace densik::io {

/// How pixel values become cell values (map_server's `mode`).
enum class MapMode { kTrinary, kScale, kRaw };

/// The keys of a map_server YAML file.
struct MapYaml {
  std::filesystem::path image;   ///< Resolved: a relative name is taken from the YAML's folder.
  double resolution = 0.0;       ///< Cell edge in metres.
  Eigen::Vector2d origin{0, 0};  ///< World position of the image's lower-left corner.
  double yaw = 0.0;              ///< Rotation of the image about `origin`, radians.
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  MapMode mode = MapMode::kTrinary;
};

/// A decoded image: `channels` samples a pixel (1 grey, 2 grey + alpha, 3 RGB, 4 RGBA), each
/// in [0, max_value]; rows from the top.
struct MapImage {
  int width = 0;
  int height = 0;
  int channels = 1;
  uint32_t max_value = 255;
  std::vector<uint16_t> samples;

  bool has_alpha() const { return channels == 2 || channels == 4; }
};

/// What to do with the cells map_server calls unknown (-1).
struct MapLoadOptions {
  /// false (the default, safe for an arm): unknown cells are obstacles. true: they are free.
  bool unknown_free = false;
};

/// Largest image accepted, in pixels, so that a hostile header cannot demand unbounded memory.
inline constexpr int64_t kMaxMapImagePixels = int64_t{1} << 26;

/// Parses map_server YAML. `yaml_path` names the file in errors and anchors a relative image.
/// @throws FileError (file:line:column: key: message) on malformed YAML or a bad key.
MapYaml ParseMapYaml(std::string_view text, const std::filesystem::path& yaml_path);

/// Decodes a PGM (P2 or P5, max value 1..65535) or PNG (any colour type, 1..16 bit), chosen by
/// the file's signature. @throws FileError naming `source` and what is wrong.
MapImage DecodeMapImage(std::string_view bytes, const std::string& source);

/// The cells map_server would publish, row-major from the bottom row (the image's top row is
/// the grid's highest): 0 free, 1..100 occupancy, -1 unknown.
std::vector<int8_t> MapServerCells(const MapImage& image, const MapYaml& yaml);

/// The occupancy grid of a map: a cell with a map_server value above 0 is occupied, 0 is free,
/// and -1 follows `options.unknown_free`.
OccupancyGrid MapToGrid(const MapImage& image, const MapYaml& yaml,
                        const MapLoadOptions& options = {});

/// Loads a map_server map: the YAML file and the image it names.
/// @throws FileError when either file is missing or malformed.
OccupancyGrid LoadMapServerMap(const std::filesystem::path& yaml_path,
                               const MapLoadOptions& options = {});

}  // namespace densik::io
