#include "map_store.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

#include "atomic_file.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/geometry.h"
#include "densik/wire/request_validation.h"

namespace densik::server {

namespace {

static_assert(std::endian::native == std::endian::little,
              "the map file format is little-endian; big-endian hosts need byte swaps here");

constexpr char kMagic[8] = {'D', 'E', 'N', 'S', 'I', 'K', 'M', 'P'};
// Version 1: the header below, then the grid as a serialized densik.v1.OccupancyGrid (origin,
// resolution, width, height, cells 0/1, yaw), read back through the upload's validation.
constexpr uint32_t kFormatVersion = 1;
constexpr std::string_view kSuffix = ".map";

#pragma pack(push, 1)
struct Header {
  char magic[8];
  uint32_t format_version;
  uint32_t header_bytes;
  uint8_t map_id[32];
  uint64_t payload_bytes;
};
#pragma pack(pop)
static_assert(sizeof(Header) == 56);

std::string HeaderBytes(const Digest& id, size_t payload_bytes) {
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.format_version = kFormatVersion;
  header.header_bytes = sizeof(Header);
  std::memcpy(header.map_id, id.data(), id.size());
  header.payload_bytes = payload_bytes;
  return std::string(reinterpret_cast<const char*>(&header), sizeof(header));
}

// The id a file's name says, or nullopt for a file that is not a map file.
std::optional<Digest> IdOfName(const std::string& name) {
  if (!name.ends_with(kSuffix)) return std::nullopt;
  return wire::ParseHexDigest(std::string_view(name).substr(0, name.size() - kSuffix.size()));
}

MapLoadResult Result(MapFileStatus status, std::string detail) {
  MapLoadResult r;
  r.status = status;
  r.detail = std::move(detail);
  return r;
}

}  // namespace

const char* MapFileStatusName(MapFileStatus status) {
  switch (status) {
    case MapFileStatus::kLoaded:
      return "loaded";
    case MapFileStatus::kMissing:
      return "missing";
    case MapFileStatus::kOtherVersion:
      return "other format version";
    case MapFileStatus::kRefused:
      return "refused";
  }
  return "unknown";
}

size_t MapStore::DigestHash::operator()(const Digest& d) const {
  size_t h;
  std::memcpy(&h, d.data(), sizeof(h));  // a SHA-256 is uniformly distributed already
  return h;
}

MapStore::MapStore(std::filesystem::path dir, size_t capacity_bytes)
    : dir_(std::move(dir)), capacity_bytes_(capacity_bytes) {
  std::filesystem::create_directories(dir_);
  const int temporaries = RemoveStaleTemporaries(dir_);
  struct Listed {
    std::filesystem::file_time_type written;
    Digest id;
    size_t bytes;
  };
  std::vector<Listed> listed;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir_, ec)) {
    const std::optional<Digest> id = IdOfName(entry.path().filename().string());
    if (!id || !entry.is_regular_file(ec)) continue;
    const auto written = entry.last_write_time(ec);
    const auto bytes = entry.file_size(ec);
    if (!ec) listed.push_back({written, *id, static_cast<size_t>(bytes)});
  }
  std::sort(listed.begin(), listed.end(),
            [](const Listed& a, const Listed& b) { return a.written < b.written; });
  std::lock_guard lock(mutex_);
  for (const Listed& file : listed) TouchLocked(file.id, file.bytes, false);
  EvictLocked(nullptr);
  spdlog::info("map store {}: {} maps on disk ({} bytes, bound {}){}", dir_.string(), index_.size(),
               bytes_, capacity_bytes_,
               temporaries > 0
                   ? fmt::format("; removed {} temporary files of killed writers", temporaries)
                   : std::string());
}

std::filesystem::path MapStore::PathOf(const std::filesystem::path& dir, const Digest& id) {
  return dir / (wire::ToHex(id) + std::string(kSuffix));
}

bool MapStore::Store(const Digest& id, const OccupancyGrid& grid) {
  const std::filesystem::path path = PathOf(dir_, id);
  std::lock_guard lock(mutex_);
  std::error_code ec;
  if (auto it = index_.find(id);
      it != index_.end() && it->second->current && std::filesystem::exists(path, ec)) {
    std::filesystem::last_write_time(path, std::filesystem::file_time_type::clock::now(), ec);
    TouchLocked(id, it->second->bytes, true);
    return true;
  }
  const std::string payload = wire::ToWire(grid).SerializeAsString();
  const std::string header = HeaderBytes(id, payload.size());
  const size_t bytes = header.size() + payload.size();
  if (bytes > capacity_bytes_) return false;
  WriteFileAtomically(path, {header, payload}, "map store");
  TouchLocked(id, bytes, true);
  ++stored_;
  EvictLocked(&id);
  return true;
}

MapLoadResult MapStore::Load(const Digest& id, const RequestLimits& limits) {
  const std::filesystem::path path = PathOf(dir_, id);
  std::lock_guard lock(mutex_);
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    ForgetLocked(id);
    return Result(MapFileStatus::kMissing, path.string());
  }
  Header header{};
  in.read(reinterpret_cast<char*>(&header), sizeof(header));
  if (in.gcount() != static_cast<std::streamsize>(sizeof(header))) {
    RefuseLocked(path, id, "shorter than the header");
    return Result(MapFileStatus::kRefused, path.string() + ": shorter than the header");
  }
  if (std::memcmp(header.magic, kMagic, sizeof(kMagic)) != 0) {
    RefuseLocked(path, id, "not a densik map file");
    return Result(MapFileStatus::kRefused, path.string() + ": not a densik map file");
  }
  if (header.format_version != kFormatVersion) {
    spdlog::debug("map store: {} is of format version {}, not {}: ignored", path.string(),
                  header.format_version, kFormatVersion);
    return Result(MapFileStatus::kOtherVersion,
                  fmt::format("{}: format version {}, not {}", path.string(), header.format_version,
                              kFormatVersion));
  }
  std::string why;
  std::string payload;
  if (header.header_bytes != sizeof(Header)) {
    why = "bad header size";
  } else if (std::memcmp(header.map_id, id.data(), id.size()) != 0) {
    why = "its header holds another map id";
  } else {
    std::error_code ec;
    const uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec || size < sizeof(Header) || size - sizeof(Header) != header.payload_bytes) {
      why =
          fmt::format("{} bytes, the header says {}", size, sizeof(Header) + header.payload_bytes);
    } else {
      payload.resize(static_cast<size_t>(header.payload_bytes));
      in.read(payload.data(), static_cast<std::streamsize>(payload.size()));
      if (in.gcount() != static_cast<std::streamsize>(payload.size())) why = "cannot be read";
    }
  }
  OccupancyGrid grid;
  if (why.empty()) {
    v1::OccupancyGrid message;
    if (!message.ParseFromString(payload)) {
      why = "the grid does not decode";
    } else if (grpc::Status s = wire::ToGrid(message, "grid", limits, false, &grid); !s.ok()) {
      why = s.error_message();
    } else if (const Digest content = wire::GridDigest(grid); content != id) {
      why = "its content hashes to " + wire::ToHex(content) + ", not to its name";
    }
  }
  if (!why.empty()) {
    RefuseLocked(path, id, why);
    return Result(MapFileStatus::kRefused, path.string() + ": " + why);
  }
  std::error_code ec;
  std::filesystem::last_write_time(path, std::filesystem::file_time_type::clock::now(), ec);
  TouchLocked(id, sizeof(Header) + payload.size(), true);
  ++loaded_;
  EvictLocked(&id);
  MapLoadResult result = Result(MapFileStatus::kLoaded, path.string());
  result.grid = std::move(grid);
  return result;
}

MapStore::Stats MapStore::stats() const {
  std::lock_guard lock(mutex_);
  return Stats{index_.size(), bytes_, capacity_bytes_, stored_, loaded_, refused_, evictions_};
}

void MapStore::TouchLocked(const Digest& id, size_t bytes, bool current) {
  ForgetLocked(id);
  lru_.push_front(File{id, bytes, current});
  index_[id] = lru_.begin();
  bytes_ += bytes;
}

void MapStore::ForgetLocked(const Digest& id) {
  auto it = index_.find(id);
  if (it == index_.end()) return;
  bytes_ -= it->second->bytes;
  lru_.erase(it->second);
  index_.erase(it);
}

void MapStore::EvictLocked(const Digest* keep) {
  auto it = lru_.end();
  while (bytes_ > capacity_bytes_ && it != lru_.begin()) {
    --it;
    if (keep != nullptr && it->id == *keep) continue;
    std::error_code ec;
    std::filesystem::remove(PathOf(dir_, it->id), ec);
    bytes_ -= it->bytes;
    index_.erase(it->id);
    it = lru_.erase(it);
    ++evictions_;
  }
}

void MapStore::RefuseLocked(const std::filesystem::path& path, const Digest& id,
                            const std::string& why) {
  std::error_code ec;
  std::filesystem::remove(path, ec);
  ForgetLocked(id);
  ++refused_;
  spdlog::warn("map store: refused {} ({}); removed it", path.string(), why);
}

}  // namespace densik::server
