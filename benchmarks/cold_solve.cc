// densik-coldsolve: greedy solves of the benchmark targets on map_1000, each after other
// memory has been written, as a served solve finds the caches after gRPC's work between two
// calls. Meant for cachegrind: the density build runs on one thread and the solves are a fixed
// number, so that the difference of two runs (say 1200 and 200 solves) divided by the
// difference of their counts is the cost of one cold solve, free of the build's. Prints the
// median and p90 of the solves' own time and a checksum of their errors (equal answers, equal
// checksum).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/sectors.h"
#include "densik/solver.h"

int main(int argc, char** argv) {
  CLI::App app{"Greedy solves on cold caches (paper-17, map_1000, benchmark targets)"};
  int solves = 200;
  int evict_kib = 4096;
  std::string variant = "ABC";
  std::string data_dir = DENSIK_BENCH_DATA_DIR;
  app.add_option("--solves", solves, "solves to run")->check(CLI::Range(1, 10'000'000));
  app.add_option("--evict-kib", evict_kib, "KiB of other memory written before each solve")
      ->check(CLI::Range(0, 1 << 20));
  app.add_option("--variant", variant, "NONE, A, AB or ABC")
      ->check(CLI::IsMember({"NONE", "A", "AB", "ABC"}));
  app.add_option("--data", data_dir, "directory of map_1000.yaml and targets.csv");
  CLI11_PARSE(app, argc, argv);

  const densik::Manipulator manipulator = densik::MakePaperManipulator(17);
  densik::DensityBuildOptions build;
  build.threads = 1;
  const densik::SectionDensities densities =
      densik::SectionDensities::Build(manipulator, {}, build);
  const densik::Solver solver(manipulator, densities);
  const densik::ObstacleField field(manipulator,
                                    densik::io::LoadMapServerMap(data_dir + "/map_1000.yaml"));
  std::vector<densik::Pose2> targets;
  for (const densik::Pose2& t : densik::LoadTargetsCsv(data_dir + "/targets.csv")) {
    if (!field.grid().OccupiedAt(t.translation())) targets.push_back(t);
  }
  densik::SolveOptions options;
  options.avoidance = variant == "NONE" ? densik::Avoidance::kNone
                      : variant == "A"  ? densik::Avoidance::kA
                      : variant == "AB" ? densik::Avoidance::kAB
                                        : densik::Avoidance::kABC;
  const densik::ObstacleField* obstacles =
      options.avoidance == densik::Avoidance::kNone ? nullptr : &field;

  std::vector<char> other(static_cast<size_t>(evict_kib) * 1024);
  std::vector<double> ns;
  ns.reserve(static_cast<size_t>(solves));
  double checksum = 0.0;
  for (int i = 0; i < solves; ++i) {
    // One write per cache line is enough to take the line.
    for (size_t k = 0; k < other.size(); k += 64) other[k] = static_cast<char>(i + k);
    const auto start = std::chrono::steady_clock::now();
    const densik::Solution solution =
        solver.Solve(targets[(static_cast<size_t>(i) * 37) % targets.size()], obstacles, options);
    ns.push_back(
        std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - start).count());
    checksum += solution.error;
  }
  std::sort(ns.begin(), ns.end());
  std::printf(
      "%d %s solves after %d KiB of other writes: median %.0f ns, p90 %.0f ns; "
      "error checksum %.9f\n",
      solves, variant.c_str(), evict_kib, ns[ns.size() / 2], ns[ns.size() * 9 / 10], checksum);
  return 0;
}
