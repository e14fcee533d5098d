// SHA-256 digests (OpenSSL EVP) for map ids and density-cache checksums.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace densik::server {

/// A SHA-256 digest.
using Digest = std::array<uint8_t, 32>;

/// Incremental SHA-256. Not copyable; one object per digest.
class Sha256 {
 public:
  /// @throws std::runtime_error when OpenSSL cannot provide SHA-256.
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;

  void Update(std::span<const uint8_t> bytes);
  void Update(std::string_view bytes);
  /// The digest of everything passed to Update. Call once.
  Digest Final();

 private:
  void* context_;  // EVP_MD_CTX*, kept out of the header
};

/// SHA-256 of a byte string.
Digest Sha256Of(std::span<const uint8_t> bytes);

/// 64 lowercase hexadecimal digits.
std::string ToHex(const Digest& digest);

/// Parses 64 hexadecimal digits (lowercase only: ids are canonical); nullopt otherwise.
std::optional<Digest> ParseHexDigest(std::string_view hex);

}  // namespace densik::server
