// densik-sim: the paper's experiment. Solves every (map, target) pair with each search variant,
// single-threaded, and reports convergence, error, collision-free rate and time per query as
// the paper's Table 1, plus JSON, the trade-off plot and an SVG drawing like Fig. 6.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "densik/collision.h"
#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/obstacle_map.h"
#include "densik/reach.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/viz/arm_figure.h"
#include "densik/viz/svg_document.h"
#include "densik/viz/tradeoff_plot.h"
#include "sim_paths.h"
#include "sim_report.h"
#include "sim_variant.h"

namespace {

using densik::Pose2;
using densik::sim::Record;
using densik::sim::Variant;
using densik::sim::VariantReport;

struct SimOptions {
  std::vector<std::string> map_files;
  bool unknown_free = false;
  std::string targets_file;
  int circle_fields = 0;
  int random_targets = 0;
  uint64_t seed = 1000;
  std::string variants = "NONE,A,AB,ABC";
  double time_budget_ms = 0.0;
  bool transitions = false;
  int path_candidates = 4;
  int64_t ordered_nodes = -1;
  double reach_cell = densik::ReachTableOptions{}.cell_size;
  int modules = 17;
  int limit = 0;
  int build_threads = 0;
  std::string json_file;
  bool by_verdict = false;
  double helper_after_ms = -1.0;
  std::string svg_file;
  std::string plot_file;
  std::string paths_file;
};

void AddFlags(CLI::App& app, SimOptions& o) {
  app.add_option("--maps", o.map_files, "map_server YAML files (e.g. ../shared/bench/map_*.yaml)")
      ->check(CLI::ExistingFile);
  app.add_flag("--unknown-free", o.unknown_free,
               "cells the maps mark unknown are free (default: occupied)");
  app.add_option("--targets", o.targets_file,
                 "target CSV (x,y,theta); default: the paper's 20 x 14 x 30 grid")
      ->check(CLI::ExistingFile);
  app.add_option("--circles", o.circle_fields,
                 "generate this many random circle fields (8-15 circles of radius 0.3-1.0 each)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--random-targets", o.random_targets,
                 "instead of the paper's grid: this many targets drawn uniformly over the same box "
                 "(x 0..18, y 0..12, any orientation), in random order, from --seed")
      ->check(CLI::Range(1, 10'000'000));
  app.add_option("--seed", o.seed, "seed of the first generated field (field i uses seed + i)");
  app.add_option("--variants", o.variants,
                 "comma-separated: the paper's NONE,A,AB,ABC; search modes BEAM<width>, "
                 "DFS<node budget>, BALANCED, EXACT, EXACT-SERIAL (no helper thread), each also as "
                 "<mode>-FREE (no obstacles); "
                 "or 'all'");
  app.add_option("--time-budget-ms", o.time_budget_ms,
                 "wall-clock budget of each search-mode query after its greedy pass (0 = none)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--ordered-nodes", o.ordered_nodes,
                 "EXACT: expansions ordered by score before the state-order phase (-1: preset)");
  app.add_option("--helper-after-ms", o.helper_after_ms,
                 "EXACT: when a helper thread joins a long search (-1: the preset's, 0: never)")
      ->check(CLI::Range(-1.0, 1e6));
  app.add_option("--reach-cell", o.reach_cell, "cell size of the search modes' reachability table")
      ->check(CLI::PositiveNumber);
  app.add_option("--modules", o.modules, "number of identical paper modules")
      ->check(CLI::Range(1, 64));
  app.add_option("--limit", o.limit,
                 "use at most this many targets per map, or with --paths this many paths (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--build-threads", o.build_threads, "threads for the density build (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--json", o.json_file, "write every figure as JSON to this file");
  app.add_flag("--by-verdict", o.by_verdict,
               "search modes: also the times of each verdict (where the tail comes from)");
  app.add_option("--svg", o.svg_file, "draw sample configurations over the first map (SVG)");
  app.add_option("--plot", o.plot_file,
                 "plot convergence against time per query for every variant (SVG)");
  app.add_flag("--transitions", o.transitions,
               "with --paths: also plan every converged step's switches (safe reconfiguration), "
               "and run SolvePath's search with transitions");
  app.add_option("--path-candidates", o.path_candidates,
                 "with --paths: configurations SolvePath's search keeps per waypoint")
      ->check(CLI::Range(1, 16));
  app.add_option("--paths", o.paths_file,
                 "instead of Table 1: solve the target paths of this CSV (path,step,x,y,theta) "
                 "in turn, each preset independently and with the fewest-switches objective; "
                 "path k over map k mod the number of maps");
}

struct Workload {
  std::string name;
  densik::OccupancyGrid grid;
  std::vector<Pose2> targets;  // those whose position is not in an occupied cell
};

// The paper's target grid: x = 18 i / 19, y = 12 j / 13, theta = -pi + 2 pi k / 30.
std::vector<Pose2> PaperTargets() {
  std::vector<Pose2> targets;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 14; ++j)
      for (int k = 0; k < 30; ++k)
        targets.emplace_back(18.0 * i / 19.0, 12.0 * j / 13.0,
                             -std::numbers::pi + 2.0 * std::numbers::pi * k / 30.0);
  return targets;
}

// Targets drawn uniformly over the paper grid's box: other poses than the grid's, in no order.
std::vector<Pose2> RandomTargets(int count, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> x(0.0, 18.0), y(0.0, 12.0);
  std::uniform_real_distribution<double> theta(-std::numbers::pi, std::numbers::pi);
  std::vector<Pose2> targets;
  targets.reserve(static_cast<size_t>(count));
  for (int i = 0; i < count; ++i) {
    const double tx = x(rng), ty = y(rng);  // in this order on every compiler
    targets.emplace_back(tx, ty, theta(rng));
  }
  return targets;
}

std::vector<Pose2> AllTargets(const SimOptions& o) {
  if (o.random_targets > 0) return RandomTargets(o.random_targets, o.seed);
  return o.targets_file.empty() ? PaperTargets() : densik::LoadTargetsCsv(o.targets_file);
}

// The maps (files, then generated circle fields), each with its free targets.
// @throws std::exception when a file cannot be read.
std::vector<Workload> LoadWorkloads(const SimOptions& o) {
  const std::vector<Pose2> all_targets = AllTargets(o);
  std::vector<Workload> workloads;
  for (const std::string& file : o.map_files) {
    workloads.push_back(
        {file, densik::io::LoadMapServerMap(file, {.unknown_free = o.unknown_free}), {}});
  }
  for (int i = 0; i < o.circle_fields; ++i) {
    const uint64_t seed = o.seed + static_cast<uint64_t>(i);
    workloads.push_back(
        {"circles seed " + std::to_string(seed),
         densik::RasterizeCircles(densik::RandomCircleField(seed), {-1.0, -6.0}, 0.1, 200, 190),
         {}});
  }
  for (Workload& w : workloads) {
    for (const Pose2& t : all_targets) {
      if (o.limit > 0 && static_cast<int>(w.targets.size()) >= o.limit) break;
      if (!w.grid.OccupiedAt(t.translation())) w.targets.push_back(t);
    }
  }
  return workloads;
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

densik::SectionDensities BuildDensities(const densik::Manipulator& manipulator, int threads,
                                        double* seconds) {
  const auto start = std::chrono::steady_clock::now();
  densik::DensityBuildOptions options;
  options.threads = threads;
  densik::SectionDensities densities = densik::SectionDensities::Build(manipulator, {}, options);
  *seconds = SecondsSince(start);
  return densities;
}

// The search modes' reachability table, built only when a search mode runs.
std::optional<densik::ReachTable> BuildReach(const densik::Manipulator& manipulator,
                                             bool any_search, double cell, double* seconds) {
  if (!any_search) return std::nullopt;
  densik::ReachTableOptions options;
  options.cell_size = cell;
  const auto start = std::chrono::steady_clock::now();
  densik::ReachTable reach = densik::ReachTable::Build(manipulator, options);
  *seconds = SecondsSince(start);
  std::printf("densik-sim: reachability table %.3f s, %.1f MiB, %d orientation bins\n", *seconds,
              static_cast<double>(reach.memory_bytes()) / (1024.0 * 1024.0), reach.theta_bins());
  return reach;
}

// Everything the variants run on, built once: the arm, its densities, the solvers and the
// maps' obstacle fields.
class Experiment {
 public:
  Experiment(const SimOptions& o, const std::vector<Workload>& workloads, bool any_search)
      : workloads_(workloads),
        manipulator_(densik::MakePaperManipulator(o.modules)),
        densities_(BuildDensities(manipulator_, o.build_threads, &build_s_)),
        solver_(manipulator_, densities_),
        reach_(BuildReach(manipulator_, any_search, o.reach_cell, &reach_build_s_)),
        searcher_(manipulator_, densities_, reach_ ? &*reach_ : nullptr) {
    fields_.reserve(workloads.size());
    for (const Workload& w : workloads) {
      const auto start = std::chrono::steady_clock::now();
      fields_.emplace_back(manipulator_, w.grid);
      field_prepare_s_.push_back(
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }
  }

  // Every (map, target) pair with one variant.
  std::vector<Record> Run(const Variant& variant, const SimOptions& o) const {
    densik::SolveOptions options;
    options.avoidance = variant.avoidance;
    densik::SearchOptions search_options = variant.search_options;
    if (o.ordered_nodes >= 0 && search_options.mode == densik::SearchMode::kDepthFirst &&
        search_options.node_budget == 0) {
      search_options.ordered_nodes = o.ordered_nodes;
    }
    if (o.helper_after_ms >= 0.0 && search_options.helper_after.count() > 0) {
      search_options.helper_after =
          std::chrono::nanoseconds(static_cast<int64_t>(o.helper_after_ms * 1e6));
    }
    search_options.time_budget =
        std::chrono::nanoseconds(static_cast<int64_t>(o.time_budget_ms * 1e6));
    std::vector<Record> records;
    for (size_t m = 0; m < workloads_.size(); ++m) {
      const densik::ObstacleField* field = variant.uses_obstacles ? &fields_[m] : nullptr;
      const std::vector<Pose2>& targets = workloads_[m].targets;
      for (size_t t = 0; t < targets.size(); ++t) {
        records.push_back(
            variant.search ? SearchRecord(m, t, searcher_.Search(targets[t], field, search_options))
                           : SolveRecord(m, t, solver_.Solve(targets[t], field, options)));
      }
    }
    return records;
  }

  // One variant's solution for a target of map `m`, with the variant's own options.
  densik::Solution Solve(const Variant& variant, size_t m, const Pose2& target) const {
    const densik::ObstacleField* field = variant.uses_obstacles ? &fields_[m] : nullptr;
    if (variant.search) return searcher_.Search(target, field, variant.search_options).solution;
    densik::SolveOptions options;
    options.avoidance = variant.avoidance;
    return solver_.Solve(target, field, options);
  }

  const densik::Manipulator& manipulator() const { return manipulator_; }
  const densik::Searcher& searcher() const { return searcher_; }
  std::vector<const densik::ObstacleField*> fields() const {
    std::vector<const densik::ObstacleField*> out;
    for (const densik::ObstacleField& f : fields_) out.push_back(&f);
    return out;
  }
  densik::sim::RunFacts facts() const {
    densik::sim::RunFacts facts{static_cast<int>(workloads_.size()), build_s_,
                                densities_.memory_bytes(), reach_ ? &*reach_ : nullptr,
                                reach_build_s_};
    facts.field_prepare_s = field_prepare_s_;
    for (const densik::ObstacleField& f : fields_) facts.field_bytes.push_back(f.memory_bytes());
    return facts;
  }

 private:
  static double Micros(std::chrono::nanoseconds t) {
    return std::chrono::duration<double, std::micro>(t).count();
  }
  static Record SolveRecord(size_t m, size_t t, const densik::Solution& s) {
    return {static_cast<int>(m), static_cast<int>(t), s.error, s.collision_free,
            Micros(s.solve_time)};
  }
  static Record SearchRecord(size_t m, size_t t, const densik::SearchResult& r) {
    return {static_cast<int>(m),       static_cast<int>(t),           r.solution.error,
            r.solution.collision_free, Micros(r.solution.solve_time), r.verdict};
  }

  const std::vector<Workload>& workloads_;
  densik::Manipulator manipulator_;
  double build_s_ = 0.0;
  double reach_build_s_ = 0.0;
  densik::SectionDensities densities_;
  densik::Solver solver_;
  std::optional<densik::ReachTable> reach_;
  densik::Searcher searcher_;
  std::vector<densik::ObstacleField> fields_;
  std::vector<double> field_prepare_s_;
};

bool WriteFile(const std::string& path, const std::string& content) {
  std::ofstream out(path);
  out << content;
  if (!out) std::cerr << "densik-sim: cannot write " << path << "\n";
  return static_cast<bool>(out);
}

std::string TradeoffPlot(const std::vector<VariantReport>& reports, const std::string& title) {
  std::vector<densik::viz::TradeoffPoint> points;
  for (const VariantReport& r : reports) {
    points.push_back({r.name, r.conv_pct[densik::sim::kReportTolerance], r.med_us, r.p99_us});
  }
  return densik::viz::TradeoffPlotSvg(points, title,
                                      densik::sim::kToleranceNames[densik::sim::kReportTolerance]);
}

// Like the paper's Fig. 6: a few configurations of the last variant run, converged ones, spread
// over the targets of the first map.
std::string SampleFigure(const Experiment& e, const Workload& first, const Variant& variant,
                         const std::vector<Record>& records) {
  std::vector<int> converged;
  for (const Record& r : records) {
    if (r.map == 0 && densik::sim::ConvergedAtReport(r)) converged.push_back(r.target);
  }
  densik::viz::ArmFigure figure{
      &first.grid, e.manipulator().base(), {}, "densik " + variant.name + " on " + first.name};
  constexpr size_t kWanted = 8;
  for (size_t k = 0; k < kWanted && !converged.empty(); ++k) {
    const Pose2& target =
        first.targets[static_cast<size_t>(converged[(k * 7919 + 13) % converged.size()])];
    figure.arms.push_back(
        {e.Solve(variant, 0, target).frames, target, densik::viz::SeriesColour(k)});
  }
  return densik::viz::ArmFigureSvg(figure);
}

// densik-sim --paths: every preset, independently and with the fewest-switches objective.
int RunPaths(const SimOptions& o, const std::vector<Workload>& workloads) {
  std::vector<std::vector<Pose2>> paths;
  try {
    paths = densik::LoadPathsCsv(o.paths_file);
    if (o.limit > 0 && static_cast<int>(paths.size()) > o.limit)
      paths.resize(static_cast<size_t>(o.limit));
  } catch (const std::exception& e) {
    std::cerr << "densik-sim: " << e.what() << "\n";
    return 1;
  }
  const Experiment experiment(o, workloads, true);
  const auto budget = std::chrono::nanoseconds(static_cast<int64_t>(o.time_budget_ms * 1e6));
  std::vector<densik::sim::PathReport> reports;
  for (densik::SearchPreset preset : {densik::SearchPreset::kFast, densik::SearchPreset::kBalanced,
                                      densik::SearchPreset::kExact}) {
    for (bool fewest : {false, true}) {
      reports.push_back(densik::sim::RunPaths(experiment.searcher(), paths, experiment.fields(),
                                              preset, fewest, budget));
      if (o.transitions) {
        reports.push_back(densik::sim::RunPaths(experiment.searcher(), paths, experiment.fields(),
                                                preset, fewest, budget, true));
      }
    }
  }
  densik::sim::PrintPathReports(reports, paths.size(), workloads.size());
  std::vector<densik::sim::PathReport> whole;
  for (densik::SearchPreset preset :
       {densik::SearchPreset::kFast, densik::SearchPreset::kBalanced}) {
    for (bool plan : {false, true}) {
      if (plan && !o.transitions) continue;
      whole.push_back(densik::sim::RunWholePaths(experiment.searcher(), paths, experiment.fields(),
                                                 preset, o.path_candidates, budget, plan));
    }
  }
  densik::sim::PrintWholePathReports(whole);
  reports.insert(reports.end(), whole.begin(), whole.end());
  if (!o.json_file.empty() &&
      !WriteFile(o.json_file, densik::sim::PathReportsJson(reports).dump(2) + "\n")) {
    return 1;
  }
  return 0;
}

int Run(const SimOptions& o) {
  std::vector<Variant> variants;
  try {
    variants = densik::sim::ParseVariantList(o.variants);
  } catch (const std::invalid_argument& e) {
    std::cerr << "densik-sim: " << e.what() << "\n";
    return 2;
  }
  if (o.map_files.empty() && o.circle_fields == 0) {
    std::cerr << "densik-sim: give --maps FILE.yaml... or --circles N (see --help)\n";
    return 2;
  }
  if (o.random_targets > 0 && !o.targets_file.empty()) {
    std::cerr << "densik-sim: --targets and --random-targets exclude each other\n";
    return 2;
  }
  std::vector<Workload> workloads;
  try {
    workloads = LoadWorkloads(o);
  } catch (const std::exception& e) {
    std::cerr << "densik-sim: " << e.what() << "\n";
    return 1;
  }
  if (!o.paths_file.empty()) return RunPaths(o, workloads);
  const bool any_search =
      std::any_of(variants.begin(), variants.end(), [](const Variant& v) { return v.search; });
  const Experiment experiment(o, workloads, any_search);

  std::vector<VariantReport> reports;
  std::map<std::string, std::vector<Record>> records_by_variant;
  for (const Variant& variant : variants) {
    records_by_variant[variant.name] = experiment.Run(variant, o);
    reports.push_back(densik::sim::Summarize(variant.name, records_by_variant[variant.name]));
  }
  const densik::sim::RunFacts facts = experiment.facts();
  densik::sim::PrintTable(reports, facts.build_s, facts.density_bytes, experiment.manipulator());
  densik::sim::PrintPreparation(facts);
  if (o.by_verdict) densik::sim::PrintTimesByVerdict(reports, records_by_variant);

  const std::string name = experiment.manipulator().name();
  if (!o.json_file.empty() &&
      !WriteFile(
          o.json_file,
          densik::sim::ReportJson(reports, experiment.manipulator(), facts).dump(2) + "\n")) {
    return 1;
  }
  if (!o.plot_file.empty() &&
      !WriteFile(o.plot_file,
                 TradeoffPlot(reports, "densik " + name + ": convergence against time (" +
                                           std::to_string(workloads.size()) + " maps)"))) {
    return 1;
  }
  if (!o.svg_file.empty() && !workloads.empty() &&
      !WriteFile(o.svg_file, SampleFigure(experiment, workloads[0], variants.back(),
                                          records_by_variant[variants.back().name]))) {
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"densik-sim: the paper's experiment (Table 1) on obstacle maps and targets"};
  SimOptions options;
  AddFlags(app, options);
  CLI11_PARSE(app, argc, argv);
  return Run(options);
}
