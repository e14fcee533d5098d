#include <png.h>

#include <csetjmp>
#include <cstring>

#include "map_image.h"

namespace densik::io::internal {
namespace {

// What libpng's callbacks see. libpng reports errors by longjmp, so the reading function below
// holds no object with a destructor between its setjmp and the end.
struct PngReader {
  std::string_view bytes;
  size_t pos = 0;
  char error[256] = {};
  MapImage* image = nullptr;
  std::vector<png_bytep>* rows = nullptr;
  std::vector<uint8_t>* raster = nullptr;
  const std::string* source = nullptr;
  bool too_large = false;
};

void ReadBytes(png_structp png, png_bytep out, png_size_t length) {
  auto* reader = static_cast<PngReader*>(png_get_io_ptr(png));
  if (reader->bytes.size() - reader->pos < length) png_error(png, "truncated file");
  std::memcpy(out, reader->bytes.data() + reader->pos, length);
  reader->pos += length;
}

void OnError(png_structp png, png_const_charp message) {
  auto* reader = static_cast<PngReader*>(png_get_error_ptr(png));
  std::strncpy(reader->error, message, sizeof(reader->error) - 1);
  png_longjmp(png, 1);
}

void OnWarning(png_structp, png_const_charp) {}

// Reads the whole image into reader.image; false (with reader.error) on a libpng error.
bool ReadPng(png_structp png, png_infop info, PngReader& reader) {
  if (setjmp(png_jmpbuf(png))) return false;
  png_set_read_fn(png, &reader, ReadBytes);
  png_set_user_limits(png, 1u << 20, 1u << 20);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info);
  const png_uint_32 height = png_get_image_height(png, info);
  if (static_cast<int64_t>(width) * height > kMaxMapImagePixels) {
    reader.too_large = true;
    return false;
  }
  const int colour = png_get_color_type(png, info);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if (colour == PNG_COLOR_TYPE_GRAY && png_get_bit_depth(png, info) < 8) {
    png_set_expand_gray_1_2_4_to_8(png);
  }
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const int depth = png_get_bit_depth(png, info);
  MapImage& image = *reader.image;
  image.width = static_cast<int>(width);
  image.height = static_cast<int>(height);
  image.channels = png_get_channels(png, info);
  image.max_value = depth == 16 ? 65535 : 255;
  const size_t row_bytes = png_get_rowbytes(png, info);
  reader.raster->resize(row_bytes * height);
  reader.rows->resize(height);
  for (png_uint_32 y = 0; y < height; ++y)
    (*reader.rows)[y] = reader.raster->data() + y * row_bytes;
  png_read_image(png, reader.rows->data());
  png_read_end(png, nullptr);
  return true;
}

}  // namespace

MapImage DecodePng(std::string_view bytes, const std::string& source) {
  MapImage image;
  std::vector<png_bytep> rows;
  std::vector<uint8_t> raster;
  PngReader reader{bytes, 0, {}, &image, &rows, &raster, &source, false};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &reader, OnError, OnWarning);
  if (png == nullptr) FailImage(source, "cannot start the PNG decoder");
  png_infop info = png_create_info_struct(png);
  const bool ok = info != nullptr && ReadPng(png, info, reader);
  png_destroy_read_struct(&png, &info, nullptr);
  if (reader.too_large) CheckImageSize(source, 1, kMaxMapImagePixels + 1);
  if (!ok) FailImage(source, std::string("bad PNG: ") + reader.error);
  if (image.channels < 1 || image.channels > 4) FailImage(source, "unexpected PNG layout");
  const size_t count =
      static_cast<size_t>(image.width) * static_cast<size_t>(image.height) * image.channels;
  image.samples.resize(count);
  const bool wide = image.max_value > 255;
  for (size_t i = 0; i < count; ++i) {
    image.samples[i] =
        wide ? static_cast<uint16_t>((raster[2 * i] << 8) | raster[2 * i + 1]) : raster[i];
  }
  return image;
}

}  // namespace densik::io::internal
