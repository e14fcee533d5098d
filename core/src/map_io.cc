#include "densik/map_io.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

namespace densik {

namespace {

std::string_view Trim(std::string_view s) {
  const auto not_space = [](char c) { return c != ' ' && c != '\t' && c != '\r' && c != '\n'; };
  while (!s.empty() && !not_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && !not_space(s.back())) s.remove_suffix(1);
  return s;
}

[[noreturn]] void Fail(const std::string& source, const std::string& what) {
  throw FormatError(source + ": " + what);
}

double ParseDouble(std::string_view text, const std::string& source, const std::string& key) {
  text = Trim(text);
  double value = 0.0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !std::isfinite(value)) {
    Fail(source, "'" + key + "' is not a finite number: '" + std::string(text) + "'");
  }
  return value;
}

std::string_view Unquote(std::string_view s) {
  s = Trim(s);
  if (s.size() >= 2 && (s.front() == '"' || s.front() == '\'') && s.back() == s.front()) {
    s = s.substr(1, s.size() - 2);
  }
  return s;
}

// Strips a YAML comment: a '#' at the start or after white space, outside quotes.
std::string_view StripComment(std::string_view line) {
  char quote = 0;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quote) {
      if (c == quote) quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '#' && (i == 0 || line[i - 1] == ' ' || line[i - 1] == '\t')) {
      return line.substr(0, i);
    }
  }
  return line;
}

// The value of 'origin': a list [x, y, yaw].
void ParseOrigin(std::string_view value, const std::string& source, MapMetadata* meta) {
  if (value.size() < 2 || value.front() != '[' || value.back() != ']') {
    Fail(source, "'origin' must be a list [x, y, yaw]");
  }
  std::string_view items = value.substr(1, value.size() - 2);
  double parts[3];
  for (int i = 0; i < 3; ++i) {
    const size_t comma = items.find(',');
    if ((i < 2) != (comma != std::string_view::npos)) {
      Fail(source, "'origin' must have exactly three numbers [x, y, yaw]");
    }
    parts[i] = ParseDouble(items.substr(0, comma), source, "origin");
    items = comma == std::string_view::npos ? std::string_view() : items.substr(comma + 1);
  }
  meta->origin = {parts[0], parts[1]};
  meta->origin_yaw = parts[2];
}

bool ParseNegate(std::string_view value, const std::string& source) {
  const std::string_view v = Unquote(value);
  if (v == "0" || v == "false" || v == "False") return false;
  if (v == "1" || v == "true" || v == "True") return true;
  Fail(source, "'negate' must be 0 or 1");
}

void CheckOriginAndThresholds(const MapMetadata& meta, const std::string& source) {
  if (meta.origin_yaw != 0.0) Fail(source, "'origin' yaw must be 0 (rotated maps unsupported)");
  if (!(meta.occupied_thresh >= 0.0 && meta.occupied_thresh <= 1.0) ||
      !(meta.free_thresh >= 0.0 && meta.free_thresh <= 1.0) ||
      meta.free_thresh > meta.occupied_thresh) {
    Fail(source, "thresholds must satisfy 0 <= free_thresh <= occupied_thresh <= 1");
  }
}

}  // namespace

MapMetadata ParseMapYaml(std::string_view text, const std::string& source) {
  MapMetadata meta;
  bool has_image = false, has_resolution = false, has_origin = false;
  std::istringstream in{std::string(text)};
  std::string raw;
  int line_number = 0;
  while (std::getline(in, raw)) {
    ++line_number;
    const std::string_view line = Trim(StripComment(raw));
    if (line.empty() || line == "---") continue;
    const size_t colon = line.find(':');
    if (colon == std::string_view::npos) {
      Fail(source, "line " + std::to_string(line_number) + " is not 'key: value'");
    }
    const std::string key(Trim(line.substr(0, colon)));
    const std::string_view value = Trim(line.substr(colon + 1));
    if (key == "image") {
      meta.image = std::string(Unquote(value));
      if (meta.image.empty()) Fail(source, "'image' is empty");
      has_image = true;
    } else if (key == "resolution") {
      meta.resolution = ParseDouble(value, source, key);
      if (!(meta.resolution > 0.0)) Fail(source, "'resolution' must be positive");
      has_resolution = true;
    } else if (key == "origin") {
      ParseOrigin(value, source, &meta);
      has_origin = true;
    } else if (key == "negate") {
      meta.negate = ParseNegate(value, source);
    } else if (key == "occupied_thresh") {
      meta.occupied_thresh = ParseDouble(value, source, key);
    } else if (key == "free_thresh") {
      meta.free_thresh = ParseDouble(value, source, key);
    } else if (key == "mode") {
      const std::string_view v = Unquote(value);
      if (v != "trinary" && v != "scale") {
        Fail(source, "'mode' " + std::string(v) + " is not supported (trinary or scale)");
      }
    }
    // Other keys (e.g. a map name) carry nothing the grid needs.
  }
  if (!has_image) Fail(source, "missing 'image'");
  if (!has_resolution) Fail(source, "missing 'resolution'");
  if (!has_origin) Fail(source, "missing 'origin'");
  CheckOriginAndThresholds(meta, source);
  return meta;
}

namespace {

// The tokens of a PGM file's text: separated by white space, '#' starting a comment to the end
// of the line.
class PgmTokens {
 public:
  PgmTokens(std::string_view bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  std::string_view Next() {
    while (pos_ < bytes_.size()) {
      const char c = bytes_[pos_];
      if (c == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        ++pos_;
      } else {
        break;
      }
    }
    const size_t start = pos_;
    while (pos_ < bytes_.size() && bytes_[pos_] != ' ' && bytes_[pos_] != '\t' &&
           bytes_[pos_] != '\r' && bytes_[pos_] != '\n' && bytes_[pos_] != '#') {
      ++pos_;
    }
    return bytes_.substr(start, pos_ - start);
  }

  // The next token as an integer in [lo, hi]; fails naming `what` otherwise.
  int64_t NextInt(const char* what, int64_t lo, int64_t hi) {
    const std::string_view tok = Next();
    int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || ec != std::errc() || ptr != tok.data() + tok.size()) {
      Fail(source_, std::string("bad or missing ") + what);
    }
    if (v < lo || v > hi) {
      Fail(source_, std::string(what) + " " + std::to_string(v) + " out of range [" +
                        std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v;
  }

  // Offset just past the last token read.
  size_t pos() const { return pos_; }

 private:
  std::string_view bytes_;
  const std::string& source_;
  size_t pos_ = 0;
};

// P5's binary raster, 1 or 2 bytes a pixel (most significant first), into `pixels`.
void ReadBinaryRaster(const unsigned char* raster, size_t bytes_per_pixel,
                      std::vector<uint16_t>& pixels) {
  for (size_t i = 0; i < pixels.size(); ++i) {
    const unsigned char* p = raster + i * bytes_per_pixel;
    pixels[i] = bytes_per_pixel == 2 ? static_cast<uint16_t>((p[0] << 8) | p[1]) : p[0];
  }
}

}  // namespace

GrayImage ParsePgm(std::string_view bytes, const std::string& source) {
  PgmTokens tokens(bytes, source);
  const std::string_view magic = tokens.Next();
  if (magic != "P2" && magic != "P5") Fail(source, "not a PGM image (magic must be P2 or P5)");
  GrayImage image;
  image.width = static_cast<int>(tokens.NextInt("width", 1, kMaxImagePixels));
  image.height = static_cast<int>(tokens.NextInt("height", 1, kMaxImagePixels));
  if (static_cast<int64_t>(image.width) * image.height > kMaxImagePixels) {
    Fail(source, "image of " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                     " pixels exceeds the limit of " + std::to_string(kMaxImagePixels));
  }
  image.max_value = static_cast<int>(tokens.NextInt("max value", 1, 65535));
  const size_t count = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  // Check that the raster can be there before allocating for it: P5 stores 1 or 2 bytes a
  // pixel, P2 at least a digit and a separator.
  const size_t remaining = bytes.size() - std::min(bytes.size(), tokens.pos());
  const size_t bytes_per_pixel = magic == "P5" && image.max_value > 255 ? 2 : 1;
  const size_t needed = magic == "P5" ? count * bytes_per_pixel + 1 : 2 * count - 1;
  if (remaining < needed) {
    Fail(source, "truncated raster: " + std::to_string(count) + " pixels need at least " +
                     std::to_string(needed) + " bytes, found " + std::to_string(remaining));
  }
  image.pixels.resize(count);

  if (magic == "P5") {
    // Exactly one white-space byte separates the header from the binary raster; the size check
    // above guarantees it is there.
    ReadBinaryRaster(reinterpret_cast<const unsigned char*>(bytes.data() + tokens.pos() + 1),
                     bytes_per_pixel, image.pixels);
  } else {
    for (size_t i = 0; i < count; ++i) {
      image.pixels[i] = static_cast<uint16_t>(tokens.NextInt("pixel value", 0, image.max_value));
    }
  }
  for (uint16_t v : image.pixels) {
    if (v > image.max_value) Fail(source, "pixel value above the max value");
  }
  return image;
}

OccupancyGrid ImageToGrid(const GrayImage& image, const MapMetadata& meta) {
  std::vector<uint8_t> cells(image.pixels.size());
  const double max_value = image.max_value;
  for (int row = 0; row < image.height; ++row) {
    const int iy = image.height - 1 - row;
    for (int ix = 0; ix < image.width; ++ix) {
      const double v = image.pixels[static_cast<size_t>(row) * image.width + ix];
      const double p = meta.negate ? v / max_value : (max_value - v) / max_value;
      const bool free = p < meta.free_thresh && p < meta.occupied_thresh;
      cells[static_cast<size_t>(iy) * image.width + ix] = free ? 0 : 1;
    }
  }
  return OccupancyGrid(meta.origin, meta.resolution, image.width, image.height, std::move(cells));
}

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FormatError(path.string() + ": cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw FormatError(path.string() + ": read error");
  return buffer.str();
}

OccupancyGrid LoadMapServerMap(const std::filesystem::path& yaml_path) {
  const MapMetadata meta = ParseMapYaml(ReadFile(yaml_path), yaml_path.string());
  std::filesystem::path image_path(meta.image);
  if (image_path.is_relative()) image_path = yaml_path.parent_path() / image_path;
  const GrayImage image = ParsePgm(ReadFile(image_path), image_path.string());
  return ImageToGrid(image, meta);
}

std::vector<Pose2> LoadTargetsCsv(const std::filesystem::path& path) {
  std::istringstream in(ReadFile(path));
  std::string line;
  if (!std::getline(in, line)) throw FormatError(path.string() + ": empty file, expected header");
  std::vector<Pose2> targets;
  int line_number = 1;
  while (std::getline(in, line)) {
    ++line_number;
    const std::string_view row = Trim(line);
    if (row.empty()) continue;
    const std::string where = path.string() + " line " + std::to_string(line_number);
    const size_t c1 = row.find(',');
    const size_t c2 = c1 == std::string_view::npos ? c1 : row.find(',', c1 + 1);
    if (c2 == std::string_view::npos || row.find(',', c2 + 1) != std::string_view::npos) {
      throw FormatError(where + ": expected x,y,theta");
    }
    const double x = ParseDouble(row.substr(0, c1), where, "x");
    const double y = ParseDouble(row.substr(c1 + 1, c2 - c1 - 1), where, "y");
    const double theta = ParseDouble(row.substr(c2 + 1), where, "theta");
    targets.emplace_back(x, y, theta);
  }
  return targets;
}

}  // namespace densik
