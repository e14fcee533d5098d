// File formats (docs/DESIGN.md section 4): ROS map_server maps (YAML + PGM) and target lists.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "densik/obstacle_map.h"
#include "densik/se2.h"

namespace densik {

/// A file that cannot be read or does not follow its format. The message names the file
/// and what is wrong.
class FormatError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The parameters of a map_server YAML file.
struct MapMetadata {
  std::string image;             ///< Path of the image, relative to the YAML file's folder.
  double resolution = 0.0;       ///< Cell edge in metres (length units).
  Eigen::Vector2d origin{0, 0};  ///< World position of the lower-left corner of the image.
  double origin_yaw = 0.0;       ///< Must be 0: rotated maps are not supported.
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
};

/// A greyscale image as read from a PGM file; row 0 is the top row.
struct GrayImage {
  int width = 0;
  int height = 0;
  int max_value = 255;
  std::vector<uint16_t> pixels;  ///< Row-major from the top row.
};

/// Largest image accepted, in pixels, so that a hostile header cannot demand unbounded memory.
inline constexpr int64_t kMaxImagePixels = int64_t{1} << 26;

/// Parses map_server YAML text. @throws FormatError naming `source` on a bad or missing key.
MapMetadata ParseMapYaml(std::string_view text, const std::string& source = "map yaml");

/// Parses a PGM image (P2 ASCII or P5 binary, max value 1..65535, '#' comments).
/// @throws FormatError naming `source` on any malformed or truncated content.
GrayImage ParsePgm(std::string_view bytes, const std::string& source = "pgm");

/// Converts an image to an occupancy grid with map_server's rule: occupancy probability
/// p = (max - v) / max (v / max when negated); p >= occupied_thresh is occupied,
/// p < free_thresh is free and anything between (unknown) counts as occupied. The image's top
/// row becomes the grid's highest row.
OccupancyGrid ImageToGrid(const GrayImage& image, const MapMetadata& meta);

/// Loads a map_server map: the YAML file and the image it names.
/// @throws FormatError when either file is missing or malformed.
OccupancyGrid LoadMapServerMap(const std::filesystem::path& yaml_path);

/// Loads targets from CSV: a header line, then `x,y,theta` per line (theta in radians).
/// @throws FormatError on a missing file, a bad line or a non-finite value.
std::vector<Pose2> LoadTargetsCsv(const std::filesystem::path& path);

/// Reads a whole file. @throws FormatError when it cannot be read.
std::string ReadFile(const std::filesystem::path& path);

}  // namespace densik
