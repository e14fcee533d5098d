#include "densik/io/map_file.h"

#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>

#include "map_image.h"

namespace densik::io {
namespace internal {

void FailImage(const std::string& source, const std::string& message) {
  throw FileError({source, 0, 0}, "", message);
}

void CheckImageSize(const std::string& source, int64_t width, int64_t height) {
  if (width * height > kMaxMapImagePixels) {
    FailImage(source, "image of " + std::to_string(width) + " x " + std::to_string(height) +
                          " pixels exceeds the limit of " + std::to_string(kMaxMapImagePixels));
  }
}

}  // namespace internal

namespace {

constexpr std::string_view kPngSignature = "\x89PNG\r\n\x1a\n";
constexpr int8_t kUnknown = -1;

std::string ReadWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw FileError({path.string(), 0, 0}, "", std::string("cannot open: ") + std::strerror(errno));
  }
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw FileError({path.string(), 0, 0}, "", "cannot read");
  return bytes;
}

// map_io's value of one pixel. Its brightness is the mean of the red, green and blue samples
// (grey counts three times), with the opacity averaged in too in trinary mode; scale mode
// makes any pixel that is not fully opaque unknown.
int8_t CellValue(const MapImage& image, const uint16_t* pixel, const MapYaml& yaml) {
  const double max = image.max_value;
  const bool colour = image.channels >= 3;
  double sum = colour ? static_cast<double>(pixel[0]) + pixel[1] + pixel[2] : 3.0 * pixel[0];
  int samples = 3;
  const double alpha = image.has_alpha() ? pixel[image.channels - 1] : max;
  if (yaml.mode == MapMode::kTrinary && image.has_alpha()) {
    sum += alpha;
    ++samples;
  }
  const double shade = sum / samples / max;
  const double occ = yaml.negate ? shade : 1.0 - shade;
  switch (yaml.mode) {
    case MapMode::kTrinary:
      if (yaml.occupied_thresh < occ) return 100;
      return occ < yaml.free_thresh ? 0 : kUnknown;
    case MapMode::kScale:
      if (alpha != max) return kUnknown;
      if (yaml.occupied_thresh < occ) return 100;
      if (occ < yaml.free_thresh) return 0;
      return static_cast<int8_t>(
          std::rint((occ - yaml.free_thresh) / (yaml.occupied_thresh - yaml.free_thresh) * 100.0));
    case MapMode::kRaw: {
      const double percent = std::round(shade * 255);
      return percent >= 0 && percent <= 100 ? static_cast<int8_t>(percent) : kUnknown;
    }
  }
  return kUnknown;
}

}  // namespace

MapImage DecodeMapImage(std::string_view bytes, const std::string& source) {
  if (bytes.starts_with(kPngSignature)) return internal::DecodePng(bytes, source);
  if (bytes.starts_with("P2") || bytes.starts_with("P5")) return internal::DecodePgm(bytes, source);
  internal::FailImage(source, "not a PGM (P2, P5) or PNG image");
}

std::vector<int8_t> MapServerCells(const MapImage& image, const MapYaml& yaml) {
  const size_t width = static_cast<size_t>(image.width);
  std::vector<int8_t> cells(width * static_cast<size_t>(image.height));
  for (int row = 0; row < image.height; ++row) {
    const size_t iy = static_cast<size_t>(image.height - 1 - row);
    for (size_t ix = 0; ix < width; ++ix) {
      const uint16_t* pixel = &image.samples[(row * width + ix) * image.channels];
      cells[iy * width + ix] = CellValue(image, pixel, yaml);
    }
  }
  return cells;
}

OccupancyGrid MapToGrid(const MapImage& image, const MapYaml& yaml, const MapLoadOptions& options) {
  const std::vector<int8_t> values = MapServerCells(image, yaml);
  std::vector<uint8_t> cells(values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    cells[i] = values[i] > 0 || (values[i] == kUnknown && !options.unknown_free) ? 1 : 0;
  }
  return OccupancyGrid(yaml.origin, yaml.resolution, image.width, image.height, std::move(cells),
                       false, yaml.yaw);
}

OccupancyGrid LoadMapServerMap(const std::filesystem::path& yaml_path,
                               const MapLoadOptions& options) {
  const MapYaml yaml = ParseMapYaml(ReadWholeFile(yaml_path), yaml_path);
  const MapImage image = DecodeMapImage(ReadWholeFile(yaml.image), yaml.image.string());
  return MapToGrid(image, yaml, options);
}

}  // namespace densik::io
