// libFuzzer target: the density cache reader (server/density_cache) on arbitrary bytes.
// The first input byte picks how the rest is used:
//   even: the rest is the whole cache file, as found on disk;
//   odd:  the rest is a payload, behind the header the server would write for it (right
//         magic, version, configuration digest, payload size and SHA-256), so that the fuzzer gets
//         past the checksum to the payload decoder (a real file needs a SHA-256 collision for
//         that). Bit 1 set: the header's function count is the second byte instead.
// A file must be rejected with a reason, never crash or allocate beyond its size; densities
// that load must be usable by the solver.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "densik/manipulator.h"
#include "densik/solver.h"
#include "density_cache.h"
#include "fuzz_support.h"

namespace {

namespace server = densik::server;

struct Context {
  densik::Manipulator arm = densik::fuzz::CacheManipulator();
  densik::DensityGridSpec spec;
  std::filesystem::path dir;
  std::filesystem::path file;
};

Context& GetContext() {
  static Context* context = [] {
    auto* c = new Context();
    const std::filesystem::path base =
        std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    c->dir = base / ("densik-fuzz-cache-" + std::to_string(::getpid()));
    std::filesystem::create_directories(c->dir);
    c->file = server::DensityCachePath(c->dir, c->arm);
    return c;
  }();
  return *context;
}

void RemoveDir() {
  std::error_code ec;
  std::filesystem::remove_all(GetContext().dir, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  GetContext();
  std::atexit(RemoveDir);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  Context& c = GetContext();
  const uint8_t mode = data[0];
  std::string file(reinterpret_cast<const char*>(data + 1), size - 1);
  if (mode & 1) {
    uint32_t num_functions = static_cast<uint32_t>(c.arm.num_modules() - 1);
    if ((mode & 2) && !file.empty()) {
      num_functions = static_cast<uint8_t>(file[0]);
      file.erase(0, 1);
    }
    file.insert(0, server::DensityCacheHeader(c.arm, c.spec, file, num_functions));
  }
  {
    std::ofstream out(c.file, std::ios::binary | std::ios::trunc);
    out.write(file.data(), static_cast<std::streamsize>(file.size()));
    DENSIK_FUZZ_CHECK(out.good());
  }

  const server::CacheLoadResult result = server::LoadDensityCache(c.dir, c.arm, c.spec);
  if (result.status != server::CacheStatus::kLoaded) {
    DENSIK_FUZZ_CHECK(!result.densities.has_value());
    DENSIK_FUZZ_CHECK(!result.detail.empty());
    return 0;
  }
  DENSIK_FUZZ_CHECK(result.densities.has_value());
  // Densities that load must not hold more than the file did (no allocation beyond its size).
  DENSIK_FUZZ_CHECK(result.densities->memory_bytes() <= 64 * file.size() + 65536);
  const densik::Solver solver(c.arm, *result.densities);
  for (const densik::Pose2& target :
       {densik::Pose2(0.8, 0.3, 0.3), densik::Pose2(-0.5, 0.4, 3.0), densik::Pose2(40.0, 0, 0)}) {
    const densik::Solution s = solver.Solve(target);
    DENSIK_FUZZ_CHECK(static_cast<int>(s.states.size()) == c.arm.num_modules());
    DENSIK_FUZZ_CHECK(std::isfinite(s.error));
  }
  return 0;
}
