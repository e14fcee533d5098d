#include <charconv>

#include "map_image.h"

namespace densik::io::internal {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

// The tokens of a PGM header or ASCII raster: separated by white space, '#' starting a comment
// to the end of the line.
class PgmTokens {
 public:
  PgmTokens(std::string_view bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  std::string_view Next() {
    while (pos_ < bytes_.size() && (IsSpace(bytes_[pos_]) || bytes_[pos_] == '#')) {
      if (bytes_[pos_] == '#') {
        while (pos_ < bytes_.size() && bytes_[pos_] != '\n') ++pos_;
      } else {
        ++pos_;
      }
    }
    const size_t start = pos_;
    while (pos_ < bytes_.size() && !IsSpace(bytes_[pos_]) && bytes_[pos_] != '#') ++pos_;
    return bytes_.substr(start, pos_ - start);
  }

  // The next token as an integer in [lo, hi].
  int64_t NextInt(const char* what, int64_t lo, int64_t hi) {
    const std::string_view token = Next();
    int64_t v = 0;
    const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), v);
    if (token.empty() || ec != std::errc() || ptr != token.data() + token.size()) {
      FailImage(source_, std::string("bad or missing ") + what);
    }
    if (v < lo || v > hi) {
      FailImage(source_, std::string(what) + " " + std::to_string(v) + " out of range [" +
                             std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v;
  }

  size_t pos() const { return pos_; }

 private:
  std::string_view bytes_;
  const std::string& source_;
  size_t pos_ = 0;
};

}  // namespace

MapImage DecodePgm(std::string_view bytes, const std::string& source) {
  PgmTokens tokens(bytes, source);
  const std::string_view magic = tokens.Next();
  if (magic != "P2" && magic != "P5") FailImage(source, "not a PGM image (P2 or P5)");
  MapImage image;
  image.width = static_cast<int>(tokens.NextInt("width", 1, kMaxMapImagePixels));
  image.height = static_cast<int>(tokens.NextInt("height", 1, kMaxMapImagePixels));
  CheckImageSize(source, image.width, image.height);
  image.max_value = static_cast<uint32_t>(tokens.NextInt("max value", 1, 65535));
  const size_t count = static_cast<size_t>(image.width) * static_cast<size_t>(image.height);
  // The raster must be able to be there before it is allocated: P5 stores 1 or 2 bytes a
  // sample, P2 at least a digit and a separator.
  const size_t remaining = bytes.size() - std::min(bytes.size(), tokens.pos());
  const size_t sample_bytes = magic == "P5" && image.max_value > 255 ? 2 : 1;
  const size_t needed = magic == "P5" ? count * sample_bytes + 1 : 2 * count - 1;
  if (remaining < needed) {
    FailImage(source, "truncated raster: " + std::to_string(count) + " pixels need at least " +
                          std::to_string(needed) + " bytes, found " + std::to_string(remaining));
  }
  image.samples.resize(count);
  if (magic == "P5") {
    // Exactly one white-space byte ends the header.
    const auto* raster = reinterpret_cast<const unsigned char*>(bytes.data() + tokens.pos() + 1);
    for (size_t i = 0; i < count; ++i) {
      const unsigned char* p = raster + i * sample_bytes;
      image.samples[i] = sample_bytes == 2 ? static_cast<uint16_t>((p[0] << 8) | p[1]) : p[0];
    }
  } else {
    for (size_t i = 0; i < count; ++i) {
      image.samples[i] = static_cast<uint16_t>(tokens.NextInt("pixel value", 0, image.max_value));
    }
  }
  for (uint16_t v : image.samples) {
    if (v > image.max_value) FailImage(source, "pixel value above the max value");
  }
  return image;
}

}  // namespace densik::io::internal
