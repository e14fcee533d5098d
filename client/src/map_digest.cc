#include "densik/map_digest.h"

#include <openssl/evp.h>

#include <cstring>
#include <stdexcept>
#include <string_view>

#include "openssl_init.h"

namespace densik {

namespace {

std::string Sha256Hex(std::span<const uint8_t> bytes) {
  internal::InitOpenSslWithoutExitHandler();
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

std::string GridDigestHex(const OccupancyGrid& grid) { return Sha256Hex(CanonicalGridBytes(grid)); }

std::string GridDigestHex(const v1::OccupancyGrid& grid) {
  const auto* cells = reinterpret_cast<const uint8_t*>(grid.cells().data());
  return Sha256Hex(CanonicalGridBytes(grid.origin().x(), grid.origin().y(), grid.resolution(),
                                      grid.width(), grid.height(),
                                      std::span(cells, grid.cells().size())));
}

}  // namespace densik
