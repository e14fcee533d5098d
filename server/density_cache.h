// On-disk cache of a manipulator's section densities (docs/DESIGN.md sections 4 and 6): one
// versioned binary file per manipulator in the cache folder, whose header holds a digest of
// everything the densities depend on and a SHA-256 of the payload. A file that is missing,
// truncated, corrupt or made for another configuration is reported and never used; the caller
// rebuilds.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/wire/digest.h"

namespace densik::server {

using wire::Digest;

/// Why a cache file was or was not used.
enum class CacheStatus {
  kLoaded,      ///< Used.
  kMissing,     ///< No file.
  kUnreadable,  ///< The file cannot be read.
  kTruncated,   ///< Shorter than its header says.
  kBadHeader,   ///< Not a densik density cache, or another format version.
  kMismatch,    ///< Made for another manipulator, grid spec or densik version.
  kChecksum,    ///< The payload's SHA-256 differs from the header's.
  kCorrupt,     ///< The payload passes the checksum but does not decode to valid densities.
  kStale,       ///< The densities differ from what this build of densik computes.
};
const char* CacheStatusName(CacheStatus status);

struct CacheLoadResult {
  CacheStatus status = CacheStatus::kMissing;
  std::string detail;                         ///< What was wrong, for the log.
  std::optional<SectionDensities> densities;  ///< Set when kLoaded.
};

/// The cache file of a manipulator: `<dir>/<name>-<fingerprint>.densities`, the fingerprint
/// (ModelFingerprint, 16 hex digits) so that an arm whose modules change gets a file of its own
/// (name characters outside [A-Za-z0-9._-] become '_').
std::filesystem::path DensityCachePath(const std::filesystem::path& dir,
                                       const Manipulator& manipulator);

/// Digest of everything the densities depend on: the cache format, densik's version, the
/// manipulator (name, base, every state's transform and body) and the grid spec.
Digest DensityConfigDigest(const Manipulator& manipulator, const DensityGridSpec& spec);

/// Loads the densities of `manipulator` from `dir`. Never throws; a bad file is reported.
/// A loaded file is also checked against a fresh build of the last two sections (a few
/// milliseconds), so that a cache written by a densik whose density build differs is stale.
CacheLoadResult LoadDensityCache(const std::filesystem::path& dir, const Manipulator& manipulator,
                                 const DensityGridSpec& spec);

/// The header a cache file starts with, ahead of `payload` (the serialized section densities,
/// `num_functions` of them) made for this manipulator and grid spec: magic, format version,
/// the configuration's digest, the payload's size and SHA-256. StoreDensityCache writes it;
/// the fuzz target frames arbitrary payloads with it to reach the decoder.
std::string DensityCacheHeader(const Manipulator& manipulator, const DensityGridSpec& spec,
                               std::string_view payload, uint32_t num_functions);

/// Writes the cache file atomically: a temporary file in `dir`, fsync, rename, fsync of `dir`.
/// Creates `dir` when missing. First removes the temporary files of writers that no longer
/// run (killed mid-write). @throws std::runtime_error on an I/O error.
void StoreDensityCache(const std::filesystem::path& dir, const Manipulator& manipulator,
                       const SectionDensities& densities);

}  // namespace densik::server
