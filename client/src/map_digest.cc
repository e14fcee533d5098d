#include "densik/map_digest.h"

#include <openssl/evp.h>

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string_view>

namespace densik {

namespace {

constexpr std::string_view kGridDigestTag = "densik.v1.OccupancyGrid\n";

template <typename T>
void AppendLittleEndian(std::vector<uint8_t>& out, T value) {
  static_assert(std::endian::native == std::endian::little, "big-endian hosts need a swap here");
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}

void AppendDouble(std::vector<uint8_t>& out, double value) {
  AppendLittleEndian(out, value == 0.0 ? 0.0 : value);  // -0 and +0 are the same grid
}

std::string Sha256Hex(std::span<const uint8_t> bytes) {
  uint8_t digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  if (EVP_Digest(bytes.data(), bytes.size(), digest, &size, EVP_sha256(), nullptr) != 1 ||
      size != 32) {
    throw std::runtime_error("map digest: OpenSSL SHA-256 failed");
  }
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * size);
  for (unsigned int k = 0; k < size; ++k) {
    hex.push_back(kDigits[digest[k] >> 4]);
    hex.push_back(kDigits[digest[k] & 15]);
  }
  return hex;
}

}  // namespace

std::vector<uint8_t> CanonicalGridBytes(double origin_x, double origin_y, double resolution,
                                        uint32_t width, uint32_t height,
                                        std::span<const uint8_t> cells) {
  std::vector<uint8_t> out;
  out.reserve(kGridDigestTag.size() + 3 * sizeof(double) + 2 * sizeof(uint32_t) + cells.size());
  out.resize(kGridDigestTag.size());
  std::memcpy(out.data(), kGridDigestTag.data(), kGridDigestTag.size());
  AppendDouble(out, origin_x);
  AppendDouble(out, origin_y);
  AppendDouble(out, resolution);
  AppendLittleEndian(out, width);
  AppendLittleEndian(out, height);
  for (uint8_t cell : cells) out.push_back(cell != 0 ? 1 : 0);
  return out;
}

std::string GridDigestHex(const OccupancyGrid& grid) {
  return Sha256Hex(CanonicalGridBytes(grid.origin().x(), grid.origin().y(), grid.resolution(),
                                      static_cast<uint32_t>(grid.width()),
                                      static_cast<uint32_t>(grid.height()), grid.cells()));
}

std::string GridDigestHex(const v1::OccupancyGrid& grid) {
  const auto* cells = reinterpret_cast<const uint8_t*>(grid.cells().data());
  return Sha256Hex(CanonicalGridBytes(grid.origin().x(), grid.origin().y(), grid.resolution(),
                                      grid.width(), grid.height(),
                                      std::span(cells, grid.cells().size())));
}

}  // namespace densik
