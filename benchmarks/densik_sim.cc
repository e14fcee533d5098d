// densik-sim: the paper's experiment (DESIGN.md section 3). Solves every (map, target) pair
// with each search variant, single-threaded, and reports convergence, error, collision-free
// rate and time per query as the paper's Table 1, plus JSON and an SVG drawing like Fig. 6.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "densik/collision.h"
#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/obstacle_map.h"
#include "densik/reach.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"

namespace {

using densik::Avoidance;
using densik::Pose2;

constexpr double kTolerances[] = {0.1, 0.2, 0.3, 0.5};
constexpr const char* kToleranceNames[] = {"0.1", "0.2", "0.3", "0.5"};
constexpr int kReportTolerance = 1;  // 0.2, the default convergence tolerance

// The paper's Table 1 (17 modules, Pentium IV 3 GHz), for comparison.
struct PaperRow {
  const char* variant;
  double convergence_pct;
  double mean_seconds;
  double mean_error;
};
constexpr PaperRow kPaperTable[] = {
    {"A", 33.8, 0.0928, 0.182}, {"AB", 32.8, 0.0933, 0.168}, {"ABC", 32.1, 0.0936, 0.167}};

struct Variant {
  std::string name;
  Avoidance avoidance;
  bool uses_obstacles;
  bool search = false;  // a search mode of densik::Searcher rather than the paper's pass
  densik::SearchOptions search_options;
};

// Whole positive number from text ("16"), or nothing.
std::optional<int64_t> ParseCount(const std::string& text) {
  if (text.empty() || text.size() > 12) return std::nullopt;
  for (const char c : text) {
    if (c < '0' || c > '9') return std::nullopt;
  }
  const int64_t v = std::stoll(text);
  return v > 0 ? std::optional<int64_t>(v) : std::nullopt;
}

// The paper's NONE, A, AB, ABC; the search modes (ABC ordering, with obstacles): BEAM<width>,
// DFS<node budget>, BALANCED, EXACT; a search mode with -FREE ignores the obstacles.
std::optional<Variant> ParseVariant(const std::string& name) {
  if (name == "NONE") return Variant{name, Avoidance::kNone, false, false, {}};
  if (name == "A") return Variant{name, Avoidance::kA, true, false, {}};
  if (name == "AB") return Variant{name, Avoidance::kAB, true, false, {}};
  if (name == "ABC") return Variant{name, Avoidance::kABC, true, false, {}};
  std::string mode = name;
  bool free_space = false;
  if (mode.size() > 5 && mode.ends_with("-FREE")) {
    free_space = true;
    mode.resize(mode.size() - 5);
  }
  Variant v{name, Avoidance::kABC, !free_space, true, {}};
  if (mode == "BALANCED") {
    v.search_options = densik::PresetOptions(densik::SearchPreset::kBalanced);
  } else if (mode == "EXACT") {
    v.search_options = densik::PresetOptions(densik::SearchPreset::kExact);
  } else if (mode.starts_with("BEAM") && ParseCount(mode.substr(4))) {
    v.search_options.mode = densik::SearchMode::kBeam;
    v.search_options.beam_width = static_cast<int>(*ParseCount(mode.substr(4)));
  } else if (mode.starts_with("DFS") && ParseCount(mode.substr(3))) {
    v.search_options.mode = densik::SearchMode::kDepthFirst;
    v.search_options.node_budget = *ParseCount(mode.substr(3));
  } else {
    return std::nullopt;
  }
  return v;
}

struct Workload {
  std::string name;
  densik::OccupancyGrid grid;
  std::vector<Pose2> targets;  // those whose position is not in an occupied cell
};

// What the report needs of one solve. Solutions themselves are not kept: 40,000 of them
// would stream tens of MiB through the caches the density functions live in and slow the
// very solves being timed.
struct Record {
  int map = 0;
  int target = 0;  // index in the workload's targets
  double error = 0.0;
  bool collision_free = false;
  double us = 0.0;
  densik::Verdict verdict = densik::Verdict::kNotFound;  // search modes only
};

// A drawn configuration.
struct Drawn {
  Pose2 target;
  densik::Solution solution;
};

struct VariantReport {
  std::string name;
  int n = 0;
  double conv_pct[4] = {0, 0, 0, 0};
  double err_all = 0.0;
  double err_conv = 0.0;
  double free_pct = 0.0;
  double med_us = 0.0;
  double p99_us = 0.0;
  double mean_us = 0.0;
  // Search modes: share of the queries proved unreachable / blocked by obstacles.
  double unreachable_pct = 0.0;
  double blocked_pct = 0.0;
};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

VariantReport Summarize(const std::string& name, const std::vector<Record>& outcomes) {
  VariantReport r;
  r.name = name;
  r.n = static_cast<int>(outcomes.size());
  if (outcomes.empty()) return r;
  std::vector<double> times_us;
  times_us.reserve(outcomes.size());
  int converged_at_report = 0, free = 0, unreachable = 0, blocked = 0;
  int converged[4] = {0, 0, 0, 0};
  double err_sum = 0.0, err_conv_sum = 0.0, time_sum = 0.0;
  for (const Record& s : outcomes) {
    times_us.push_back(s.us);
    time_sum += s.us;
    err_sum += s.error;
    free += s.collision_free;
    unreachable += s.verdict == densik::Verdict::kUnreachable;
    blocked += s.verdict == densik::Verdict::kBlocked;
    for (int t = 0; t < 4; ++t) converged[t] += s.collision_free && s.error <= kTolerances[t];
    if (s.collision_free && s.error <= kTolerances[kReportTolerance]) {
      ++converged_at_report;
      err_conv_sum += s.error;
    }
  }
  const double n = static_cast<double>(outcomes.size());
  for (int t = 0; t < 4; ++t) r.conv_pct[t] = 100.0 * converged[t] / n;
  r.err_all = err_sum / n;
  r.err_conv = converged_at_report ? err_conv_sum / converged_at_report : 0.0;
  r.free_pct = 100.0 * free / n;
  r.unreachable_pct = 100.0 * unreachable / n;
  r.blocked_pct = 100.0 * blocked / n;
  r.med_us = Percentile(times_us, 0.5);
  r.p99_us = Percentile(times_us, 0.99);
  r.mean_us = time_sum / n;
  return r;
}

// The targets of DESIGN.md section 3: x = 18 i / 19, y = 12 j / 13, theta = -pi + 2 pi k / 30.
std::vector<Pose2> PaperTargets() {
  std::vector<Pose2> targets;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 14; ++j)
      for (int k = 0; k < 30; ++k)
        targets.emplace_back(18.0 * i / 19.0, 12.0 * j / 13.0,
                             -std::numbers::pi + 2.0 * std::numbers::pi * k / 30.0);
  return targets;
}

int64_t PeakRssBytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return 0;
}

std::string SvgDrawing(const Workload& workload, const densik::Manipulator& manipulator,
                       const std::vector<Drawn>& shown, const std::string& title) {
  const densik::OccupancyGrid& g = workload.grid;
  const double x0 = g.origin().x(), y0 = g.origin().y();
  const double w = g.width() * g.resolution(), h = g.height() * g.resolution();
  const double scale = 40.0;  // pixels per length unit
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w * scale << "' height='"
      << h * scale + 30 << "' viewBox='" << x0 << " " << -(y0 + h) - 0.75 << " " << w << " "
      << h + 0.75 << "'>\n";
  svg << "<text x='" << x0 + 0.2 << "' y='" << -(y0 + h) - 0.25
      << "' font-size='0.4' font-family='sans-serif'>" << title << "</text>\n";
  svg << "<rect x='" << x0 << "' y='" << -(y0 + h) << "' width='" << w << "' height='" << h
      << "' fill='white' stroke='#888' stroke-width='0.02'/>\n";
  svg << "<g transform='scale(1,-1)' shape-rendering='crispEdges'>\n";
  // Occupied cells, merged into horizontal runs.
  for (int iy = 0; iy < g.height(); ++iy) {
    for (int ix = 0; ix < g.width();) {
      if (!g.Occupied(ix, iy)) {
        ++ix;
        continue;
      }
      int end = ix;
      while (end < g.width() && g.Occupied(end, iy)) ++end;
      svg << "<rect x='" << x0 + ix * g.resolution() << "' y='" << y0 + iy * g.resolution()
          << "' width='" << (end - ix) * g.resolution() << "' height='" << g.resolution()
          << "' fill='#555'/>\n";
      ix = end;
    }
  }
  const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                           "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  int c = 0;
  for (const Drawn& o : shown) {
    const char* colour = colours[c++ % 8];
    svg << "<polyline fill='none' stroke='" << colour << "' stroke-width='0.06' points='"
        << manipulator.base().x() << "," << manipulator.base().y();
    for (const Pose2& f : o.solution.frames) svg << " " << f.x() << "," << f.y();
    svg << "'/>\n";
    const Pose2& t = o.target;
    svg << "<circle cx='" << t.x() << "' cy='" << t.y() << "' r='0.12' fill='none' stroke='"
        << colour << "' stroke-width='0.04'/>\n";
    svg << "<line x1='" << t.x() << "' y1='" << t.y() << "' x2='" << t.x() + 0.5 * t.cos_theta()
        << "' y2='" << t.y() + 0.5 * t.sin_theta() << "' stroke='" << colour
        << "' stroke-width='0.04'/>\n";
  }
  svg << "<circle cx='" << manipulator.base().x() << "' cy='" << manipulator.base().y()
      << "' r='0.15' fill='black'/>\n";
  svg << "</g>\n</svg>\n";
  return svg.str();
}

// The trade-off of the variants: convergence at the report tolerance against the median
// time per query (log scale), the p99 as a whisker to the right.
std::string TradeoffSvg(const std::vector<VariantReport>& reports, const std::string& title) {
  const double w = 760, h = 420, left = 70, right = 150, top = 40, bottom = 50;
  double lo = 1e9, hi = 1e-9;
  for (const VariantReport& r : reports) {
    lo = std::min(lo, std::max(r.med_us, 0.1));
    hi = std::max(hi, std::max(r.p99_us, r.med_us));
  }
  const double x0 = std::floor(std::log10(lo)), x1 = std::ceil(std::log10(hi));
  double y_lo = 100.0, y_hi = 0.0;
  for (const VariantReport& r : reports) {
    y_lo = std::min(y_lo, r.conv_pct[kReportTolerance]);
    y_hi = std::max(y_hi, r.conv_pct[kReportTolerance]);
  }
  y_lo = std::floor(y_lo / 10.0) * 10.0;
  y_hi = std::min(100.0, std::ceil(y_hi / 10.0) * 10.0 + 5.0);
  auto px = [&](double us) {
    return left +
           (std::log10(std::max(us, 0.1)) - x0) / std::max(x1 - x0, 1.0) * (w - left - right);
  };
  auto py = [&](double pct) {
    return top + (y_hi - pct) / std::max(y_hi - y_lo, 1.0) * (h - top - bottom);
  };
  std::ostringstream svg;
  svg << "<svg xmlns='http://www.w3.org/2000/svg' width='" << w << "' height='" << h
      << "' font-family='sans-serif' font-size='12'>\n<rect width='100%' height='100%' "
         "fill='white'/>\n<text x='"
      << left << "' y='22' font-size='14'>" << title << "</text>\n";
  for (double e = x0; e <= x1; e += 1.0) {
    const double x = px(std::pow(10.0, e));
    svg << "<line x1='" << x << "' y1='" << top << "' x2='" << x << "' y2='" << h - bottom
        << "' stroke='#ddd'/>\n<text x='" << x - 14 << "' y='" << h - bottom + 16 << "'>"
        << (e < 3 ? std::to_string(static_cast<int>(std::pow(10.0, e))) + " us"
                  : std::to_string(static_cast<int>(std::pow(10.0, e - 3))) + " ms")
        << "</text>\n";
  }
  for (double pct = y_lo; pct <= y_hi + 1e-9; pct += 5.0) {
    const double y = py(pct);
    svg << "<line x1='" << left << "' y1='" << y << "' x2='" << w - right << "' y2='" << y
        << "' stroke='#ddd'/>\n<text x='" << left - 40 << "' y='" << y + 4 << "'>" << pct
        << "%</text>\n";
  }
  svg << "<text x='" << left + 150 << "' y='" << h - 12
      << "'>time per query: median (dot) to p99 (whisker), log scale</text>\n";
  svg << "<text x='14' y='" << top + 150 << "' transform='rotate(-90 14 " << top + 150
      << ")'>converged at tolerance " << kToleranceNames[kReportTolerance] << "</text>\n";
  const char* colours[] = {"#d62728", "#1f77b4", "#2ca02c", "#ff7f0e",
                           "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  int c = 0;
  // Labels right of the whisker, moved down until they overlap no label placed before.
  struct Box {
    double x0, x1, y;
  };
  std::vector<Box> placed;
  for (const VariantReport& r : reports) {
    const char* colour = colours[c++ % 8];
    const double x = px(r.med_us), x99 = px(r.p99_us), y = py(r.conv_pct[kReportTolerance]);
    const double label_x = x99 + 6;
    const double label_w = 7.0 * static_cast<double>(r.name.size() + 7);
    double label_y = y + 4;
    for (bool moved = true; moved;) {
      moved = false;
      for (const Box& b : placed) {
        // Only a move down counts: in floating point (b.y + 13) - b.y can round below 13, and
        // a label already at b.y + 13 would then be "moved" onto itself forever.
        if (label_x < b.x1 && b.x0 < label_x + label_w && std::abs(label_y - b.y) < 13 &&
            b.y + 13 > label_y) {
          label_y = b.y + 13;
          moved = true;
        }
      }
    }
    placed.push_back({label_x, label_x + label_w, label_y});
    svg << "<line x1='" << x << "' y1='" << y << "' x2='" << x99 << "' y2='" << y << "' stroke='"
        << colour << "' stroke-width='2'/>\n<line x1='" << x99 << "' y1='" << y - 5 << "' x2='"
        << x99 << "' y2='" << y + 5 << "' stroke='" << colour
        << "' stroke-width='2'/>\n<circle cx='" << x << "' cy='" << y << "' r='5' fill='" << colour
        << "'/>\n<text x='" << label_x << "' y='" << label_y << "' fill='" << colour << "'>"
        << r.name << " " << std::round(r.conv_pct[kReportTolerance] * 10.0) / 10.0 << "%</text>\n";
  }
  svg << "</svg>\n";
  return svg.str();
}

void PrintTable(const std::vector<VariantReport>& reports, double build_s, size_t density_bytes,
                const densik::Manipulator& manipulator) {
  std::printf("densik-sim: %s, %d modules, density build %.3f s, %.1f MiB\n",
              manipulator.name().c_str(), manipulator.num_modules(), build_s,
              static_cast<double>(density_bytes) / (1024.0 * 1024.0));
  std::printf("%-11s %6s %8s %8s %8s %8s %8s %8s %7s %9s %9s %9s %7s %7s\n", "variant", "n",
              "conv0.1", "conv0.2", "conv0.3", "conv0.5", "err_all", "err_conv", "free%", "med_us",
              "p99_us", "mean_us", "unrch%", "blckd%");
  for (const VariantReport& r : reports) {
    std::printf(
        "%-11s %6d %7.2f%% %7.2f%% %7.2f%% %7.2f%% %8.4f %8.4f %6.2f%% %9.2f %9.2f %9.2f %6.2f%% "
        "%6.2f%%\n",
        r.name.c_str(), r.n, r.conv_pct[0], r.conv_pct[1], r.conv_pct[2], r.conv_pct[3], r.err_all,
        r.err_conv, r.free_pct, r.med_us, r.p99_us, r.mean_us, r.unreachable_pct, r.blocked_pct);
  }
  std::printf("\npaper Table 1 (Pentium IV 3 GHz): convergence %% / mean time / mean error\n");
  for (const PaperRow& row : kPaperTable) {
    const auto it = std::find_if(reports.begin(), reports.end(),
                                 [&](const VariantReport& r) { return r.name == row.variant; });
    std::printf("  %-4s paper %5.1f%% %9.1f us %6.3f", row.variant, row.convergence_pct,
                row.mean_seconds * 1e6, row.mean_error);
    if (it != reports.end()) {
      std::printf("   | densik %5.1f%% %9.2f us %6.3f (x%.0f faster)",
                  it->conv_pct[kReportTolerance], it->mean_us, it->err_all,
                  row.mean_seconds * 1e6 / std::max(it->mean_us, 1e-9));
    }
    std::printf("\n");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"densik-sim: the paper's experiment (Table 1) on obstacle maps and targets"};
  std::vector<std::string> map_files;
  std::string targets_file;
  int circle_fields = 0;
  uint64_t seed = 1000;
  std::string variants_arg = "NONE,A,AB,ABC";
  std::string json_file, svg_file;
  int modules = 17;
  int limit = 0;
  int build_threads = 0;
  app.add_option("--maps", map_files, "map_server YAML files (e.g. ../shared/bench/map_*.yaml)")
      ->check(CLI::ExistingFile);
  app.add_option("--targets", targets_file,
                 "target CSV (x,y,theta); default: the 20 x 14 x 30 grid of DESIGN.md section 3")
      ->check(CLI::ExistingFile);
  app.add_option("--circles", circle_fields,
                 "generate this many random circle fields (8-15 circles of radius 0.3-1.0 each)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--seed", seed, "seed of the first generated field (field i uses seed + i)");
  app.add_option("--variants", variants_arg,
                 "comma-separated: the paper's NONE,A,AB,ABC; search modes BEAM<width>, "
                 "DFS<node budget>, BALANCED, EXACT, each also as <mode>-FREE (no obstacles); "
                 "or 'all'");
  double time_budget_ms = 0.0;
  app.add_option("--time-budget-ms", time_budget_ms,
                 "wall-clock budget of each search-mode query after its greedy pass (0 = none)")
      ->check(CLI::NonNegativeNumber);
  int64_t ordered_nodes = -1;
  app.add_option("--ordered-nodes", ordered_nodes,
                 "EXACT: expansions ordered by score before the state-order phase (-1: preset)");
  double reach_cell = densik::ReachTableOptions{}.cell_size;
  app.add_option("--reach-cell", reach_cell, "cell size of the search modes' reachability table")
      ->check(CLI::PositiveNumber);
  app.add_option("--modules", modules, "number of identical paper modules")
      ->check(CLI::Range(1, 64));
  app.add_option("--limit", limit, "use at most this many targets per map (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--build-threads", build_threads, "threads for the density build (0 = all)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--json", json_file, "write every figure as JSON to this file");
  app.add_option("--svg", svg_file, "draw sample configurations over the first map (SVG)");
  std::string plot_file;
  app.add_option("--plot", plot_file,
                 "plot convergence against time per query for every variant (SVG)");
  CLI11_PARSE(app, argc, argv);

  std::vector<Variant> variants;
  {
    std::string list = variants_arg == "all"
                           ? "NONE,A,AB,ABC,BEAM16,BALANCED,EXACT,BALANCED-FREE,EXACT-FREE"
                           : variants_arg;
    std::stringstream ss(list);
    std::string name;
    while (std::getline(ss, name, ',')) {
      const auto v = ParseVariant(name);
      if (!v) {
        std::cerr << "densik-sim: unknown variant '" << name
                  << "' (NONE, A, AB, ABC, BEAM<w>, DFS<n>, BALANCED, EXACT, <mode>-FREE or all)\n";
        return 2;
      }
      variants.push_back(*v);
    }
  }
  if (map_files.empty() && circle_fields == 0) {
    std::cerr << "densik-sim: give --maps FILE.yaml... or --circles N (see --help)\n";
    return 2;
  }

  std::vector<Pose2> all_targets;
  try {
    all_targets = targets_file.empty() ? PaperTargets() : densik::LoadTargetsCsv(targets_file);
  } catch (const std::exception& e) {
    std::cerr << "densik-sim: " << e.what() << "\n";
    return 1;
  }

  std::vector<Workload> workloads;
  try {
    for (const std::string& file : map_files) {
      workloads.push_back({file, densik::LoadMapServerMap(file), {}});
    }
  } catch (const std::exception& e) {
    std::cerr << "densik-sim: " << e.what() << "\n";
    return 1;
  }
  for (int i = 0; i < circle_fields; ++i) {
    const auto circles = densik::RandomCircleField(seed + static_cast<uint64_t>(i));
    workloads.push_back({"circles seed " + std::to_string(seed + static_cast<uint64_t>(i)),
                         densik::RasterizeCircles(circles, {-1.0, -6.0}, 0.1, 200, 190),
                         {}});
  }
  for (Workload& w : workloads) {
    for (const Pose2& t : all_targets) {
      if (limit > 0 && static_cast<int>(w.targets.size()) >= limit) break;
      if (!w.grid.OccupiedAt(t.translation())) w.targets.push_back(t);
    }
  }

  const densik::Manipulator manipulator = densik::MakePaperManipulator(modules);
  const auto build_start = std::chrono::steady_clock::now();
  densik::DensityBuildOptions build_options;
  build_options.threads = build_threads;
  const densik::SectionDensities densities =
      densik::SectionDensities::Build(manipulator, {}, build_options);
  const double build_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - build_start).count();
  const densik::Solver solver(manipulator, densities);

  // The search modes' reachability table, built only when a search mode runs.
  const bool any_search =
      std::any_of(variants.begin(), variants.end(), [](const Variant& v) { return v.search; });
  std::optional<densik::ReachTable> reach;
  double reach_build_s = 0.0;
  if (any_search) {
    densik::ReachTableOptions reach_options;
    reach_options.cell_size = reach_cell;
    const auto reach_start = std::chrono::steady_clock::now();
    reach = densik::ReachTable::Build(manipulator, reach_options);
    reach_build_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - reach_start).count();
    std::printf("densik-sim: reachability table %.3f s, %.1f MiB, %d orientation bins\n",
                reach_build_s, static_cast<double>(reach->memory_bytes()) / (1024.0 * 1024.0),
                reach->theta_bins());
  }
  const densik::Searcher searcher(manipulator, densities, reach ? &*reach : nullptr);

  std::vector<densik::ObstacleField> fields;
  fields.reserve(workloads.size());
  for (const Workload& w : workloads) fields.emplace_back(manipulator, w.grid);

  std::vector<VariantReport> reports;
  std::map<std::string, std::vector<Record>> records_by_variant;
  for (const Variant& variant : variants) {
    std::vector<Record>& records = records_by_variant[variant.name];
    densik::SolveOptions options;
    options.avoidance = variant.avoidance;
    densik::SearchOptions search_options = variant.search_options;
    if (ordered_nodes >= 0 && search_options.mode == densik::SearchMode::kDepthFirst &&
        search_options.node_budget == 0) {
      search_options.ordered_nodes = ordered_nodes;
    }
    search_options.time_budget =
        std::chrono::nanoseconds(static_cast<int64_t>(time_budget_ms * 1e6));
    for (size_t m = 0; m < workloads.size(); ++m) {
      const densik::ObstacleField* field = variant.uses_obstacles ? &fields[m] : nullptr;
      const std::vector<Pose2>& targets = workloads[m].targets;
      for (size_t t = 0; t < targets.size(); ++t) {
        if (variant.search) {
          const densik::SearchResult r = searcher.Search(targets[t], field, search_options);
          records.push_back(
              {static_cast<int>(m), static_cast<int>(t), r.solution.error,
               r.solution.collision_free,
               std::chrono::duration<double, std::micro>(r.solution.solve_time).count(),
               r.verdict});
          continue;
        }
        const densik::Solution s = solver.Solve(targets[t], field, options);
        records.push_back({static_cast<int>(m), static_cast<int>(t), s.error, s.collision_free,
                           std::chrono::duration<double, std::micro>(s.solve_time).count()});
      }
    }
    reports.push_back(Summarize(variant.name, records));
  }

  PrintTable(reports, build_s, densities.memory_bytes(), manipulator);

  if (!json_file.empty()) {
    nlohmann::json j;
    j["manipulator"] = manipulator.name();
    j["modules"] = manipulator.num_modules();
    j["maps"] = static_cast<int>(workloads.size());
    j["build_s"] = build_s;
    j["density_bytes"] = densities.memory_bytes();
    if (reach) {
      j["reach_build_s"] = reach_build_s;
      j["reach_bytes"] = reach->memory_bytes();
    }
    j["peak_rss_bytes"] = PeakRssBytes();
    for (const VariantReport& r : reports) {
      nlohmann::json v;
      for (int t = 0; t < 4; ++t) v["conv"][kToleranceNames[t]] = r.conv_pct[t];
      v["err_all"] = r.err_all;
      v["err_conv"] = r.err_conv;
      v["free_pct"] = r.free_pct;
      v["med_us"] = r.med_us;
      v["p99_us"] = r.p99_us;
      v["mean_us"] = r.mean_us;
      v["n"] = r.n;
      v["unreachable_pct"] = r.unreachable_pct;
      v["blocked_pct"] = r.blocked_pct;
      j["variants"][r.name] = v;
    }
    std::ofstream out(json_file);
    out << j.dump(2) << "\n";
    if (!out) {
      std::cerr << "densik-sim: cannot write " << json_file << "\n";
      return 1;
    }
  }

  if (!plot_file.empty()) {
    std::ofstream out(plot_file);
    out << TradeoffSvg(reports, "densik " + manipulator.name() + ": convergence against time (" +
                                    std::to_string(workloads.size()) + " maps)");
    if (!out) {
      std::cerr << "densik-sim: cannot write " << plot_file << "\n";
      return 1;
    }
  }

  if (!svg_file.empty() && !workloads.empty()) {
    // Like the paper's Fig. 6: a few configurations of the most avoidance-aware variant run,
    // converged ones first, spread over the targets of the first map.
    const Variant& shown_variant = variants.back();
    std::vector<int> converged_on_first_map;
    for (const Record& r : records_by_variant[shown_variant.name]) {
      if (r.map == 0 && r.collision_free && r.error <= kTolerances[kReportTolerance]) {
        converged_on_first_map.push_back(r.target);
      }
    }
    densik::SolveOptions options;
    options.avoidance = shown_variant.avoidance;
    std::vector<Drawn> shown;
    const size_t wanted = 8;
    for (size_t k = 0; k < wanted && !converged_on_first_map.empty(); ++k) {
      const Pose2& target = workloads[0].targets[static_cast<size_t>(
          converged_on_first_map[(k * 7919 + 13) % converged_on_first_map.size()])];
      const densik::ObstacleField* field = shown_variant.uses_obstacles ? &fields[0] : nullptr;
      shown.push_back(
          {target, shown_variant.search
                       ? searcher.Search(target, field, shown_variant.search_options).solution
                       : solver.Solve(target, field, options)});
    }
    std::ofstream out(svg_file);
    out << SvgDrawing(workloads[0], manipulator, shown,
                      "densik " + shown_variant.name + " on " + workloads[0].name);
    if (!out) {
      std::cerr << "densik-sim: cannot write " << svg_file << "\n";
      return 1;
    }
  }
  return 0;
}
