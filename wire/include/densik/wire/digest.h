// SHA-256 digests (OpenSSL EVP) and their hexadecimal form: map ids, the map digest a client
// computes before uploading, and the density cache's checksums.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "densik/obstacle_map.h"
#include "densik/v1/inverse_kinematics.pb.h"

namespace densik::wire {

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

/// The map id of a grid: SHA-256 of its canonical content (CanonicalGridBytes: a format tag,
/// origin, resolution, width, height and the cells normalized to 0/1). outside_occupied is not
/// part of it: it is a per-request option.
Digest GridDigest(const OccupancyGrid& grid);

/// GridDigest as 64 lowercase hexadecimal digits: the map_id PutObstacleMap returns for the
/// grid, computed by a client before (or without) uploading it.
std::string GridDigestHex(const OccupancyGrid& grid);
/// @copydoc GridDigestHex(const OccupancyGrid&)
std::string GridDigestHex(const v1::OccupancyGrid& grid);

}  // namespace densik::wire
