// densik-densitybuild: builds the section densities of a manipulator description file with
// its own (scaled) grid, and prints the estimate made before the build, the build's wall time,
// the densities' memory and the process's peak resident size. --repeat chains the file's
// modules several times, e.g. the 8-module mixed example four times for a 32-module arm.
// With --digest it also prints a digest of every stored code, so that two builds can be compared
// bit for bit.
#include <sys/resource.h>

#include <bit>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "densik/density.h"
#include "densik/density_memory.h"
#include "densik/io/manipulator_file.h"

namespace {

double Mebibytes(size_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

double PeakResidentMebibytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is in KiB on Linux
}

// FNV-1a over each section's box, bins, scale and codes: equal digests mean equal densities.
class Fnv1a {
 public:
  void Add(uint64_t value) {
    for (int byte = 0; byte < 8; ++byte) {
      hash_ = (hash_ ^ ((value >> (8 * byte)) & 0xff)) * 0x100000001b3ULL;
    }
  }
  uint64_t hash() const { return hash_; }

 private:
  uint64_t hash_ = 0xcbf29ce484222325ULL;
};

uint64_t CodesDigest(const densik::SectionDensities& densities) {
  Fnv1a fnv;
  for (int i = 0; i + 1 < densities.num_modules(); ++i) {
    const densik::DensityFunction& f = densities.AfterModule(i);
    for (int v : {f.min_ix(), f.min_iy(), f.size_x(), f.size_y(), f.mirrored() ? 1 : 0}) {
      fnv.Add(static_cast<uint64_t>(v));
    }
    for (int bin : f.occupied_bins()) fnv.Add(static_cast<uint64_t>(bin));
    fnv.Add(std::bit_cast<uint64_t>(f.scale()));
    for (uint16_t code : f.codes()) fnv.Add(code);
  }
  return fnv.hash();
}

densik::Manipulator Repeated(const densik::Manipulator& arm, int times) {
  std::vector<densik::Module> modules;
  for (int t = 0; t < times; ++t) {
    modules.insert(modules.end(), arm.modules().begin(), arm.modules().end());
  }
  return densik::Manipulator(arm.name() + "-x" + std::to_string(times), modules, arm.base());
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Density build time and memory of a manipulator description file"};
  std::string path;
  int repeat = 1;
  int threads = 0;
  bool digest = false;
  app.add_option("file", path, "manipulator description file (YAML)")->required();
  app.add_option("--repeat", repeat, "chain the file's modules this many times")
      ->check(CLI::Range(1, 64));
  app.add_option("--threads", threads, "build threads (0: one per hardware thread)")
      ->check(CLI::Range(0, 256));
  app.add_flag("--digest", digest, "print a digest of the stored codes (to compare builds)");
  CLI11_PARSE(app, argc, argv);

  try {
    const densik::io::ManipulatorFile file = densik::io::ReadManipulatorFile(path);
    const densik::Manipulator arm = Repeated(file.arm.manipulator, repeat);
    const densik::DensityGridSpec& spec = file.arm.settings.density;
    const size_t estimate = densik::EstimateDensityMemoryBytes(arm, spec);
    densik::DensityBuildOptions options;
    options.threads = threads;
    const auto start = std::chrono::steady_clock::now();
    const densik::SectionDensities densities = densik::SectionDensities::Build(arm, spec, options);
    const std::chrono::duration<double> seconds = std::chrono::steady_clock::now() - start;
    std::printf("%s: %d modules (%s), cell %g m, %d orientation bins\n", arm.name().c_str(),
                arm.num_modules(), arm.identical_modules() ? "identical" : "not identical",
                spec.cell_size, spec.orientation_bins);
    std::printf("estimate %.1f MiB, built %.1f MiB in %.2f s, peak resident %.1f MiB\n",
                Mebibytes(estimate), Mebibytes(densities.memory_bytes()), seconds.count(),
                PeakResidentMebibytes());
    if (digest) {
      std::printf("codes digest %016llx\n",
                  static_cast<unsigned long long>(CodesDigest(densities)));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "densik-densitybuild: %s\n", e.what());
    return 1;
  }
  return 0;
}
