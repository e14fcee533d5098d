// Google Benchmark micro-benchmarks: one solve per variant on the paper benchmark, and the
// density build. Data: the benchmark copy in tests/data/bench (DENSIK_BENCH_DATA_DIR).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <string>
#include <vector>

#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/reach.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/transition.h"

namespace {

struct Fixture {
  densik::Manipulator manipulator = densik::MakePaperManipulator(17);
  densik::SectionDensities densities = densik::SectionDensities::Build(manipulator);
  densik::Solver solver{manipulator, densities};
  densik::ObstacleField field{
      manipulator,
      densik::io::LoadMapServerMap(std::string(DENSIK_BENCH_DATA_DIR) + "/map_1000.yaml")};
  std::vector<densik::Pose2> targets;
  Fixture() {
    for (const densik::Pose2& t :
         densik::LoadTargetsCsv(std::string(DENSIK_BENCH_DATA_DIR) + "/targets.csv")) {
      if (!field.grid().OccupiedAt(t.translation())) targets.push_back(t);
    }
  }
};

const Fixture& Shared() {
  static const Fixture fixture;
  return fixture;
}

void BM_Solve(benchmark::State& state) {
  const Fixture& f = Shared();
  densik::SolveOptions options;
  options.avoidance = static_cast<densik::Avoidance>(state.range(0));
  const densik::ObstacleField* field =
      options.avoidance == densik::Avoidance::kNone ? nullptr : &f.field;
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(f.solver.Solve(f.targets[i], field, options));
    i = (i + 1) % f.targets.size();
  }
  state.SetLabel(options.avoidance == densik::Avoidance::kNone ? "NONE"
                 : options.avoidance == densik::Avoidance::kA  ? "A"
                 : options.avoidance == densik::Avoidance::kAB ? "AB"
                                                               : "ABC");
}
BENCHMARK(BM_Solve)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

// The same target again and again: every read hits the cache, the compute floor of a solve.
void BM_SolveCached(benchmark::State& state) {
  const Fixture& f = Shared();
  densik::SolveOptions options;
  options.avoidance = static_cast<densik::Avoidance>(state.range(0));
  const densik::ObstacleField* field =
      options.avoidance == densik::Avoidance::kNone ? nullptr : &f.field;
  for (auto _ : state) benchmark::DoNotOptimize(f.solver.Solve(f.targets[4000], field, options));
}
BENCHMARK(BM_SolveCached)->DenseRange(0, 3)->Unit(benchmark::kMicrosecond);

// Greedy ABC solves with state.range(0) KiB of other memory written before each: the served
// solve's situation, where gRPC's work between two calls empties the caches. Only the solve is
// timed (manual time: PauseTiming costs microseconds itself).
void BM_SolveAfterEviction(benchmark::State& state) {
  const Fixture& f = Shared();
  std::vector<char> other(static_cast<size_t>(state.range(0)) * 1024 + 64);
  size_t i = 0;
  for (auto _ : state) {
    std::fill(other.begin(), other.end(), static_cast<char>(i));
    benchmark::ClobberMemory();
    const auto start = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(f.solver.Solve(f.targets[i], &f.field, {}));
    state.SetIterationTime(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    i = (i + 7) % f.targets.size();
  }
}
BENCHMARK(BM_SolveAfterEviction)
    ->Arg(0)
    ->Arg(1024)
    ->Arg(4096)
    ->Arg(32768)
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

void BM_DensityBuild(benchmark::State& state) {
  const densik::Manipulator manipulator =
      densik::MakePaperManipulator(static_cast<int>(state.range(0)));
  densik::DensityBuildOptions options;
  options.threads = static_cast<int>(state.range(1));
  for (auto _ : state) {
    benchmark::DoNotOptimize(densik::SectionDensities::Build(manipulator, {}, options));
  }
}
BENCHMARK(BM_DensityBuild)->Args({17, 1})->Args({17, 2})->Unit(benchmark::kMillisecond);

void BM_ObstacleFieldPrepare(benchmark::State& state) {
  const Fixture& f = Shared();
  for (auto _ : state) {
    benchmark::DoNotOptimize(densik::ObstacleField(f.manipulator, f.field.grid()));
  }
}
BENCHMARK(BM_ObstacleFieldPrepare)->Unit(benchmark::kMicrosecond);

}  // namespace

// The search presets over the benchmark's targets (every query, converging or not). The
// reachability table is built once, outside the timing.
void BM_Search(benchmark::State& state) {
  const Fixture& f = Shared();
  static const densik::ReachTable reach = densik::ReachTable::Build(f.manipulator);
  const densik::Searcher searcher(f.manipulator, f.densities, &reach);
  const auto preset = static_cast<densik::SearchPreset>(state.range(0));
  densik::SearchOptions options = densik::PresetOptions(preset);
  options.time_budget = std::chrono::milliseconds(20);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(searcher.Search(f.targets[i], &f.field, options));
    i = (i + 1) % f.targets.size();
  }
  state.SetLabel(std::string(densik::PresetName(preset)));
}
BENCHMARK(BM_Search)
    ->Arg(static_cast<int>(densik::SearchPreset::kFast))
    ->Arg(static_cast<int>(densik::SearchPreset::kBalanced))
    ->Arg(static_cast<int>(densik::SearchPreset::kExact))
    ->Unit(benchmark::kMicrosecond);

// Transition plans between consecutive collision-free greedy answers on map_1000 (far apart:
// about 7 of 17 modules differ), on the grid alone (0) and with the field's distance map (1).
void BM_PlanTransition(benchmark::State& state) {
  const Fixture& f = Shared();
  static const std::vector<std::vector<int>> configs = [&f] {
    std::vector<std::vector<int>> out;
    for (size_t i = 0; i < f.targets.size() && out.size() < 200; ++i) {
      const densik::Solution s = f.solver.Solve(f.targets[i], &f.field, {});
      if (s.collision_free) out.push_back(s.states);
    }
    return out;
  }();
  densik::TransitionOptions options;
  options.max_motions = 512;
  const bool with_field = state.range(0) == 1;
  size_t i = 0;
  for (auto _ : state) {
    const auto& from = configs[i];
    const auto& to = configs[(i + 1) % configs.size()];
    benchmark::DoNotOptimize(
        with_field
            ? densik::PlanTransition(&f.field, f.manipulator, from, to, densik::Pose2(), options)
            : densik::PlanTransition(f.field.grid(), f.manipulator, from, to, densik::Pose2(),
                                     options));
    i = (i + 1) % configs.size();
  }
  state.SetLabel(with_field ? "field" : "grid");
}
BENCHMARK(BM_PlanTransition)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ReachTableBuild(benchmark::State& state) {
  const Fixture& f = Shared();
  for (auto _ : state) benchmark::DoNotOptimize(densik::ReachTable::Build(f.manipulator));
}
BENCHMARK(BM_ReachTableBuild)->Unit(benchmark::kMillisecond)->Iterations(3);

BENCHMARK_MAIN();
