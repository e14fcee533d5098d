// Registered obstacle maps kept on disk (docs/DESIGN.md, "Map store"), so that a restarted
// server answers solves by map_id without a new upload: one file per map in
// `<cache-dir>/maps/`, named by its id (`<64 hex digits>.map`), written atomically, bounded in
// bytes with the least recently used files removed first. A file is used only when its content
// hashes to its name; one that does not (corrupt, truncated, renamed) is removed, one of
// another format version is left alone and ignored.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <list>
#include <mutex>
#include <optional>
#include <string>
#include <unordered_map>

#include "densik/obstacle_map.h"
#include "densik/wire/digest.h"
#include "densik/wire/request_limits.h"

namespace densik::server {

using wire::Digest;
using wire::RequestLimits;

/// What reading a map file came to.
enum class MapFileStatus {
  kLoaded,        ///< The grid, its content hashing to the file's name.
  kMissing,       ///< No file of that name.
  kOtherVersion,  ///< A map file of another format version: ignored, left in place.
  kRefused,       ///< Unreadable, truncated, corrupt, over the limits or not hashing to its
                  ///< name: removed.
};
const char* MapFileStatusName(MapFileStatus status);

struct MapLoadResult {
  MapFileStatus status = MapFileStatus::kMissing;
  std::string detail;                 ///< The file, and what was wrong.
  std::optional<OccupancyGrid> grid;  ///< Set when kLoaded (outside free).
};

/// The store. Thread-safe.
class MapStore {
 public:
  /// Opens (creating it when missing) the folder `dir`: lists its map files, oldest
  /// modification first as least recently used, removes the temporary files of writers killed
  /// mid-write, and the least recently used files over `capacity_bytes`.
  /// @throws std::runtime_error when the folder cannot be created.
  MapStore(std::filesystem::path dir, size_t capacity_bytes);

  /// The file of a map: `<dir>/<hex id>.map`.
  static std::filesystem::path PathOf(const std::filesystem::path& dir, const Digest& id);

  /// Writes the map's file unless the store holds it already, removing least recently used
  /// files to stay within the capacity. @return false when the file alone would exceed the
  /// capacity (nothing written). @throws std::runtime_error on an I/O error.
  bool Store(const Digest& id, const OccupancyGrid& grid);

  /// Reads a map's file, checking it against `limits` as an upload would be (a limit lowered
  /// since it was written refuses it) and its content against its name. A refused file is
  /// removed and logged. Marks the file as recently used.
  MapLoadResult Load(const Digest& id, const RequestLimits& limits);

  struct Stats {
    size_t files = 0;  ///< Map files of this store's format (and others' it listed).
    size_t bytes = 0;
    size_t capacity_bytes = 0;
    uint64_t stored = 0;     ///< Files written.
    uint64_t loaded = 0;     ///< Files read back into memory.
    uint64_t refused = 0;    ///< Files refused and removed.
    uint64_t evictions = 0;  ///< Files removed for the capacity.
  };
  Stats stats() const;
  const std::filesystem::path& dir() const { return dir_; }

 private:
  struct DigestHash {
    size_t operator()(const Digest& d) const;
  };
  struct File {
    Digest id{};
    size_t bytes = 0;
    bool current = false;  // written or read by this store (else only listed: maybe another
                           // format version, which a Store replaces)
  };
  using Lru = std::list<File>;  // most recently used first

  // Records a file as most recently used. Locked.
  void TouchLocked(const Digest& id, size_t bytes, bool current);
  void ForgetLocked(const Digest& id);
  // Removes least recently used files other than `keep` until the total fits. Locked.
  void EvictLocked(const Digest* keep);
  void RefuseLocked(const std::filesystem::path& path, const Digest& id, const std::string& why);

  const std::filesystem::path dir_;
  const size_t capacity_bytes_;
  mutable std::mutex mutex_;
  size_t bytes_ = 0;
  uint64_t stored_ = 0, loaded_ = 0, refused_ = 0, evictions_ = 0;
  Lru lru_;
  std::unordered_map<Digest, Lru::iterator, DigestHash> index_;
};

}  // namespace densik::server
