#include "density_cache.h"

#include "atomic_file.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <span>
#include <stdexcept>
#include <system_error>
#include <vector>

#ifndef DENSIK_VERSION
#error "DENSIK_VERSION must be defined by the build"
#endif

namespace densik::server {

using wire::Sha256;
using wire::Sha256Of;

namespace {

static_assert(std::endian::native == std::endian::little,
              "the cache format is little-endian; big-endian hosts need byte swaps here");

constexpr char kMagic[8] = {'D', 'E', 'N', 'S', 'I', 'K', 'D', 'C'};
// Version 2: the header below, then per section density: int32 min_ix, min_iy, size_x,
// size_y; float64 scale; uint32 bin count, uint32 flags; int32 bins[]; uint64 code count;
// uint16 codes[] (DensityFunction::codes(), including its trailing zero). Flags: bit 0 is
// DensityFunction::mirrored(), the other bits zero. (Version 1 had no flags: a zero there.)
constexpr uint32_t kFormatVersion = 2;
constexpr uint32_t kFlagMirrored = 1;

#pragma pack(push, 1)
struct Header {
  char magic[8];
  uint32_t format_version;
  uint32_t header_bytes;
  uint8_t config_digest[32];
  uint64_t payload_bytes;
  uint8_t payload_digest[32];
  uint32_t num_functions;
  uint32_t reserved;
};
#pragma pack(pop)
static_assert(sizeof(Header) == 96);

// Appends plain values to a byte buffer.
class Writer {
 public:
  template <typename T>
  void Put(const T& value) {
    const auto* p = reinterpret_cast<const char*>(&value);
    bytes_.append(p, sizeof(T));
  }
  template <typename T>
  void PutArray(std::span<const T> values) {
    bytes_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
  }
  const std::string& bytes() const { return bytes_; }

 private:
  std::string bytes_;
};

// Reads plain values from a byte span; every read is bounds-checked.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  bool Get(T* value) {
    if (bytes_.size() - offset_ < sizeof(T)) return false;
    std::memcpy(value, bytes_.data() + offset_, sizeof(T));
    offset_ += sizeof(T);
    return true;
  }
  template <typename T>
  bool GetArray(uint64_t count, std::vector<T>* values) {
    const char* data = nullptr;
    if (!Take(count, sizeof(T), &data)) return false;
    values->resize(static_cast<size_t>(count));
    if (count > 0) std::memcpy(values->data(), data, count * sizeof(T));  // data() may be null
    return true;
  }
  // Points at `count` items of `size` bytes in place, without copying them.
  bool Take(uint64_t count, size_t size, const char** data) {
    if (count > (bytes_.size() - offset_) / size) return false;
    *data = bytes_.data() + offset_;
    offset_ += count * size;
    return true;
  }
  bool AtEnd() const { return offset_ == bytes_.size(); }

 private:
  std::string_view bytes_;
  size_t offset_ = 0;
};

template <typename T>
void HashValue(Sha256& sha, const T& value) {
  sha.Update(std::span(reinterpret_cast<const uint8_t*>(&value), sizeof(T)));
}

void HashString(Sha256& sha, const std::string& s) {
  HashValue(sha, static_cast<uint64_t>(s.size()));
  sha.Update(s);
}

void HashPose(Sha256& sha, const Pose2& pose) {
  HashValue(sha, pose.x());
  HashValue(sha, pose.y());
  HashValue(sha, pose.theta());
}

std::string SerializePayload(const SectionDensities& densities) {
  Writer w;
  for (int i = 0; i + 1 < densities.num_modules(); ++i) {
    const DensityFunction& f = densities.AfterModule(i);
    w.Put(static_cast<int32_t>(f.min_ix()));
    w.Put(static_cast<int32_t>(f.min_iy()));
    w.Put(static_cast<int32_t>(f.size_x()));
    w.Put(static_cast<int32_t>(f.size_y()));
    w.Put(f.scale());
    w.Put(static_cast<uint32_t>(f.occupied_bins().size()));
    w.Put(f.mirrored() ? kFlagMirrored : uint32_t{0});
    for (int b : f.occupied_bins()) w.Put(static_cast<int32_t>(b));
    w.Put(static_cast<uint64_t>(f.codes().size()));
    w.PutArray(f.codes());
  }
  return w.bytes();
}

bool SameFunction(const DensityFunction& a, const DensityFunction& b) {
  return a.min_ix() == b.min_ix() && a.min_iy() == b.min_iy() && a.size_x() == b.size_x() &&
         a.size_y() == b.size_y() && a.scale() == b.scale() && a.mirrored() == b.mirrored() &&
         a.occupied_bins() == b.occupied_bins() && std::ranges::equal(a.codes(), b.codes());
}

// Rebuilds one density function from its stored codes (DensityFunction::FromCodes validates
// the parts and takes them as they are).
std::optional<DensityFunction> DecodeFunction(const DensityGridSpec& spec, Reader& reader,
                                              std::string* error) {
  int32_t min_ix, min_iy, size_x, size_y;
  double scale;
  uint32_t num_bins, flags;
  if (!reader.Get(&min_ix) || !reader.Get(&min_iy) || !reader.Get(&size_x) ||
      !reader.Get(&size_y) || !reader.Get(&scale) || !reader.Get(&num_bins) ||
      !reader.Get(&flags)) {
    *error = "payload ends inside a function header";
    return std::nullopt;
  }
  if ((flags & ~kFlagMirrored) != 0 || num_bins > static_cast<uint32_t>(spec.orientation_bins)) {
    *error = "bad function header";
    return std::nullopt;
  }
  std::vector<int32_t> bins;
  uint64_t num_codes = 0;
  const char* code_bytes = nullptr;
  if (!reader.GetArray(num_bins, &bins) || !reader.Get(&num_codes) ||
      !reader.Take(num_codes, sizeof(uint16_t), &code_bytes)) {
    *error = "payload ends inside a function";
    return std::nullopt;
  }
  std::vector<uint16_t> codes(static_cast<size_t>(num_codes));
  if (!codes.empty()) std::memcpy(codes.data(), code_bytes, codes.size() * sizeof(uint16_t));
  try {
    return DensityFunction::FromCodes(spec, min_ix, min_iy, size_x, size_y,
                                      std::vector<int>(bins.begin(), bins.end()), scale, codes,
                                      (flags & kFlagMirrored) != 0);
  } catch (const std::invalid_argument& e) {
    *error = std::string("function parts disagree: ") + e.what();
    return std::nullopt;
  }
}

std::string SanitizedName(const std::string& name) {
  std::string out = name;
  for (char& c : out) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    if (!ok) c = '_';
  }
  if (out.empty() || out[0] == '.') out.insert(out.begin(), '_');
  return out;
}

// Compares the last two stored sections with a fresh build of a chain of the last three
// modules (whose sections are those same two), a cheap canary for a changed density build.
bool MatchesFreshBuild(const Manipulator& manipulator, const SectionDensities& stored,
                       const DensityGridSpec& spec) {
  const int p = manipulator.num_modules();
  if (p < 3) {
    return p < 2 || SameFunction(SectionDensities::Build(manipulator, spec).AfterModule(0),
                                 stored.AfterModule(0));
  }
  const std::vector<Module> tail(manipulator.modules().end() - 3, manipulator.modules().end());
  const SectionDensities fresh =
      SectionDensities::Build(Manipulator("cache-canary", tail), spec, {.threads = 1});
  return SameFunction(fresh.AfterModule(0), stored.AfterModule(p - 3)) &&
         SameFunction(fresh.AfterModule(1), stored.AfterModule(p - 2));
}

// A read-only private mapping of a whole file: the cache is read once, page by page, without
// copying it into freshly faulted heap memory.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0) return;
    struct stat st {};
    if (::fstat(fd, &st) == 0 && st.st_size >= 0) {
      size_ = static_cast<size_t>(st.st_size);
      if (size_ == 0) {
        ok_ = true;
      } else {
        void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE | MAP_POPULATE, fd, 0);
        if (p != MAP_FAILED) {
          data_ = p;
          ok_ = true;
        }
      }
    }
    ::close(fd);
  }
  ~MappedFile() {
    if (data_ != nullptr) ::munmap(data_, size_);
  }
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  bool ok() const { return ok_; }
  std::string_view bytes() const {
    return data_ == nullptr ? std::string_view()
                            : std::string_view(static_cast<char*>(data_), size_);
  }

 private:
  void* data_ = nullptr;
  size_t size_ = 0;
  bool ok_ = false;
};

CacheLoadResult Fail(CacheStatus status, std::string detail) {
  CacheLoadResult r;
  r.status = status;
  r.detail = std::move(detail);
  return r;
}

}  // namespace

const char* CacheStatusName(CacheStatus status) {
  switch (status) {
    case CacheStatus::kLoaded:
      return "loaded";
    case CacheStatus::kMissing:
      return "missing";
    case CacheStatus::kUnreadable:
      return "unreadable";
    case CacheStatus::kTruncated:
      return "truncated";
    case CacheStatus::kBadHeader:
      return "bad header";
    case CacheStatus::kMismatch:
      return "configuration mismatch";
    case CacheStatus::kChecksum:
      return "checksum mismatch";
    case CacheStatus::kCorrupt:
      return "corrupt";
    case CacheStatus::kStale:
      return "stale";
  }
  return "unknown";
}

std::filesystem::path DensityCachePath(const std::filesystem::path& dir,
                                       const Manipulator& manipulator) {
  return dir / fmt::format("{}-{:016x}.densities", SanitizedName(manipulator.name()),
                           ModelFingerprint(manipulator));
}

Digest DensityConfigDigest(const Manipulator& manipulator, const DensityGridSpec& spec) {
  Sha256 sha;
  sha.Update(std::string_view("densik density cache\n"));
  HashValue(sha, kFormatVersion);
  HashString(sha, DENSIK_VERSION);
  HashValue(sha, static_cast<int64_t>(kDensityBuildVersion));
  HashString(sha, manipulator.name());
  HashPose(sha, manipulator.base());
  HashValue(sha, static_cast<uint64_t>(manipulator.num_modules()));
  for (const Module& module : manipulator.modules()) {
    HashValue(sha, static_cast<uint64_t>(module.states.size()));
    for (const ModuleState& state : module.states) {
      HashPose(sha, state.transform);
      HashValue(sha, static_cast<uint64_t>(state.body.size()));
      for (const Eigen::Vector2d& p : state.body) {
        HashValue(sha, p.x());
        HashValue(sha, p.y());
      }
    }
  }
  HashValue(sha, spec.cell_size);
  HashValue(sha, static_cast<int64_t>(spec.orientation_bins));
  return sha.Final();
}

CacheLoadResult LoadDensityCache(const std::filesystem::path& dir, const Manipulator& manipulator,
                                 const DensityGridSpec& spec) {
  const std::filesystem::path path = DensityCachePath(dir, manipulator);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Fail(CacheStatus::kMissing, path.string());
  const MappedFile file(path);
  if (!file.ok()) return Fail(CacheStatus::kUnreadable, path.string());
  const std::string_view bytes = file.bytes();
  if (bytes.size() < sizeof(Header)) {
    return Fail(CacheStatus::kTruncated, path.string() + ": shorter than the header");
  }
  Header header;
  std::memcpy(&header, bytes.data(), sizeof(Header));
  if (std::memcmp(header.magic, kMagic, sizeof(kMagic)) != 0 ||
      header.format_version != kFormatVersion || header.header_bytes != sizeof(Header)) {
    return Fail(CacheStatus::kBadHeader, path.string() + ": not a version " +
                                             std::to_string(kFormatVersion) + " density cache");
  }
  const Digest config = DensityConfigDigest(manipulator, spec);
  if (std::memcmp(header.config_digest, config.data(), config.size()) != 0) {
    return Fail(CacheStatus::kMismatch,
                path.string() + ": made for another manipulator, grid spec or densik version");
  }
  if (header.payload_bytes != bytes.size() - sizeof(Header)) {
    return Fail(CacheStatus::kTruncated,
                path.string() + ": payload of " + std::to_string(bytes.size() - sizeof(Header)) +
                    " bytes, header says " + std::to_string(header.payload_bytes));
  }
  const std::string_view payload = bytes.substr(sizeof(Header));
  const Digest payload_digest =
      Sha256Of(std::span(reinterpret_cast<const uint8_t*>(payload.data()), payload.size()));
  if (std::memcmp(header.payload_digest, payload_digest.data(), payload_digest.size()) != 0) {
    return Fail(CacheStatus::kChecksum, path.string() + ": payload SHA-256 differs");
  }
  if (header.num_functions != static_cast<uint32_t>(std::max(manipulator.num_modules() - 1, 0))) {
    return Fail(CacheStatus::kMismatch, path.string() + ": wrong number of section densities");
  }
  Reader reader(payload);
  std::vector<DensityFunction> functions;
  functions.reserve(header.num_functions);
  for (uint32_t i = 0; i < header.num_functions; ++i) {
    std::string error;
    std::optional<DensityFunction> f = DecodeFunction(spec, reader, &error);
    if (!f) {
      return Fail(CacheStatus::kCorrupt,
                  path.string() + ": section " + std::to_string(i) + ": " + error);
    }
    functions.push_back(std::move(*f));
  }
  if (!reader.AtEnd()) return Fail(CacheStatus::kCorrupt, path.string() + ": trailing bytes");
  SectionDensities densities =
      SectionDensities::FromParts(spec, ModelFingerprint(manipulator), std::move(functions));
  if (!MatchesFreshBuild(manipulator, densities, spec)) {
    return Fail(CacheStatus::kStale,
                path.string() + ": differs from this build's densities (density build changed)");
  }
  CacheLoadResult result;
  result.status = CacheStatus::kLoaded;
  result.detail = path.string();
  result.densities = std::move(densities);
  return result;
}

std::string DensityCacheHeader(const Manipulator& manipulator, const DensityGridSpec& spec,
                               std::string_view payload, uint32_t num_functions) {
  Header header{};
  std::memcpy(header.magic, kMagic, sizeof(kMagic));
  header.format_version = kFormatVersion;
  header.header_bytes = sizeof(Header);
  const Digest config = DensityConfigDigest(manipulator, spec);
  std::memcpy(header.config_digest, config.data(), config.size());
  header.payload_bytes = payload.size();
  const Digest digest =
      Sha256Of(std::span(reinterpret_cast<const uint8_t*>(payload.data()), payload.size()));
  std::memcpy(header.payload_digest, digest.data(), digest.size());
  header.num_functions = num_functions;
  return std::string(reinterpret_cast<const char*>(&header), sizeof(header));
}

void StoreDensityCache(const std::filesystem::path& dir, const Manipulator& manipulator,
                       const SectionDensities& densities) {
  std::filesystem::create_directories(dir);
  const std::string payload = SerializePayload(densities);
  const std::string header =
      DensityCacheHeader(manipulator, densities.spec(), payload,
                         static_cast<uint32_t>(std::max(densities.num_modules() - 1, 0)));

  const std::filesystem::path path = DensityCachePath(dir, manipulator);
  RemoveStaleTemporaries(dir, path.filename().string() + ".tmp.");
  WriteFileAtomically(path, {header, payload}, "density cache");
}

}  // namespace densik::server
