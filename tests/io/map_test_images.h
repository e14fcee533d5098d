// Test images written from their spec: PGM by hand, PNG through libpng's writer.
#pragma once

#include <png.h>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace densik::test {

/// A PNG's content: `channels` samples a pixel (or palette indices for PNG_COLOR_TYPE_PALETTE),
/// rows from the top.
struct PngSpec {
  PngSpec(int w, int h, int type, int depth, std::vector<uint16_t> values)
      : width(w), height(h), colour_type(type), bit_depth(depth), samples(std::move(values)) {}

  int width = 0;
  int height = 0;
  int colour_type = PNG_COLOR_TYPE_GRAY;
  int bit_depth = 8;
  std::vector<uint16_t> samples;
  std::vector<png_color> palette;      ///< For PNG_COLOR_TYPE_PALETTE.
  std::vector<uint8_t> palette_alpha;  ///< tRNS of a palette image (may be shorter).
  bool interlaced = false;             ///< Adam7.
};

inline int SamplesPerPixel(int colour_type) {
  switch (colour_type) {
    case PNG_COLOR_TYPE_GRAY_ALPHA:
      return 2;
    case PNG_COLOR_TYPE_RGB:
      return 3;
    case PNG_COLOR_TYPE_RGB_ALPHA:
      return 4;
    default:
      return 1;
  }
}

inline void WritePng(const std::filesystem::path& path, const PngSpec& spec) {
  FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw std::runtime_error("cannot write " + path.string());
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    throw std::runtime_error("libpng failed writing " + path.string());
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, spec.width, spec.height, spec.bit_depth, spec.colour_type,
               spec.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (spec.colour_type == PNG_COLOR_TYPE_PALETTE) {
    png_set_PLTE(png, info, spec.palette.data(), static_cast<int>(spec.palette.size()));
    if (!spec.palette_alpha.empty()) {
      png_set_tRNS(png, info, spec.palette_alpha.data(),
                   static_cast<int>(spec.palette_alpha.size()), nullptr);
    }
  }
  png_write_info(png, info);
  const int n = SamplesPerPixel(spec.colour_type);
  const int bytes = spec.bit_depth == 16 ? 2 : 1;
  const size_t row_bytes = static_cast<size_t>(spec.width) * n * bytes;
  std::vector<uint8_t> raster(row_bytes * spec.height);
  std::vector<png_bytep> rows(spec.height);
  for (int y = 0; y < spec.height; ++y) {
    uint8_t* row = raster.data() + y * row_bytes;
    rows[y] = row;
    for (int k = 0; k < spec.width * n; ++k) {
      const uint16_t v = spec.samples[static_cast<size_t>(y) * spec.width * n + k];
      if (bytes == 2) {
        row[2 * k] = static_cast<uint8_t>(v >> 8);
        row[2 * k + 1] = static_cast<uint8_t>(v & 0xff);
      } else {
        row[k] = static_cast<uint8_t>(v);
      }
    }
  }
  if (spec.interlaced) png_set_interlace_handling(png);
  png_write_image(png, rows.data());
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(file);
}

/// A PGM: "P2" (ASCII) or "P5" (binary, 2 bytes a sample when max_value > 255), rows from the
/// top.
inline std::string PgmBytes(const std::string& magic, int width, int height, int max_value,
                            const std::vector<uint16_t>& samples) {
  std::string out = magic + "\n# written by the test\n" + std::to_string(width) + " " +
                    std::to_string(height) + "\n" + std::to_string(max_value) + "\n";
  for (size_t i = 0; i < samples.size(); ++i) {
    if (magic == "P2") {
      out += std::to_string(samples[i]) + ((i + 1) % width == 0 ? "\n" : " ");
    } else if (max_value > 255) {
      out.push_back(static_cast<char>(samples[i] >> 8));
      out.push_back(static_cast<char>(samples[i] & 0xff));
    } else {
      out.push_back(static_cast<char>(samples[i]));
    }
  }
  return out;
}

}  // namespace densik::test
