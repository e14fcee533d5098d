// The image decoders behind DecodeMapImage. Internal to densik_io.
#pragma once

#include <string>
#include <string_view>

#include "densik/io/map_file.h"

namespace densik::io::internal {

/// A PGM image: P2 (ASCII) or P5 (binary, 2 bytes a sample most significant first when the max
/// value is above 255), '#' comments in the header.
MapImage DecodePgm(std::string_view bytes, const std::string& source);

/// A PNG image through libpng: palettes expand to RGB, a tRNS chunk to an alpha channel, grey
/// of 1, 2 or 4 bits to 8 bits; 16-bit samples are kept.
MapImage DecodePng(std::string_view bytes, const std::string& source);

/// Throws the FileError of an image: "SOURCE: MESSAGE".
[[noreturn]] void FailImage(const std::string& source, const std::string& message);

/// Refuses an image of more than kMaxMapImagePixels pixels.
void CheckImageSize(const std::string& source, int64_t width, int64_t height);

}  // namespace densik::io::internal
