#include "densik/wire/digest.h"

#include <openssl/evp.h>

#include <stdexcept>

#include "densik/wire/openssl_init.h"

namespace densik::wire {

namespace {
EVP_MD_CTX* Context(void* p) { return static_cast<EVP_MD_CTX*>(p); }
}  // namespace

Sha256::Sha256() {
  InitOpenSslWithoutExitHandler();
  context_ = EVP_MD_CTX_new();
  if (context_ == nullptr || EVP_DigestInit_ex(Context(context_), EVP_sha256(), nullptr) != 1) {
    EVP_MD_CTX_free(Context(context_));
    throw std::runtime_error("sha256: OpenSSL EVP initialization failed");
  }
}

Sha256::~Sha256() { EVP_MD_CTX_free(Context(context_)); }

void Sha256::Update(std::span<const uint8_t> bytes) {
  if (bytes.empty()) return;
  if (EVP_DigestUpdate(Context(context_), bytes.data(), bytes.size()) != 1) {
    throw std::runtime_error("sha256: EVP_DigestUpdate failed");
  }
}

void Sha256::Update(std::string_view bytes) {
  Update(std::span(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size()));
}

Digest Sha256::Final() {
  Digest digest{};
  unsigned int size = 0;
  if (EVP_DigestFinal_ex(Context(context_), digest.data(), &size) != 1 || size != digest.size()) {
    throw std::runtime_error("sha256: EVP_DigestFinal_ex failed");
  }
  return digest;
}

Digest Sha256Of(std::span<const uint8_t> bytes) {
  Sha256 sha;
  sha.Update(bytes);
  return sha.Final();
}

std::string ToHex(const Digest& digest) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(2 * digest.size());
  for (uint8_t byte : digest) {
    hex.push_back(kDigits[byte >> 4]);
    hex.push_back(kDigits[byte & 15]);
  }
  return hex;
}

std::optional<Digest> ParseHexDigest(std::string_view hex) {
  Digest digest{};
  if (hex.size() != 2 * digest.size()) return std::nullopt;
  auto nibble = [](char c) -> int {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
  };
  for (size_t k = 0; k < digest.size(); ++k) {
    const int hi = nibble(hex[2 * k]);
    const int lo = nibble(hex[2 * k + 1]);
    if (hi < 0 || lo < 0) return std::nullopt;
    digest[k] = static_cast<uint8_t>(hi * 16 + lo);
  }
  return digest;
}

Digest GridDigest(const OccupancyGrid& grid) { return Sha256Of(CanonicalGridBytes(grid)); }

std::string GridDigestHex(const OccupancyGrid& grid) { return ToHex(GridDigest(grid)); }

std::string GridDigestHex(const v1::OccupancyGrid& grid) {
  const auto* cells = reinterpret_cast<const uint8_t*>(grid.cells().data());
  return ToHex(Sha256Of(CanonicalGridBytes(grid.origin().x(), grid.origin().y(), grid.resolution(),
                                           grid.width(), grid.height(),
                                           std::span(cells, grid.cells().size()), grid.yaw())));
}

}  // namespace densik::wire
