// densik-sim's figures: what each solve leaves, the summary of a variant (the paper's Table 1
// columns), the table as printed, and the JSON report.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "densik/manipulator.h"
#include "densik/reach.h"
#include "densik/search.h"

namespace densik::sim {

inline constexpr double kTolerances[] = {0.1, 0.2, 0.3, 0.5};
inline constexpr const char* kToleranceNames[] = {"0.1", "0.2", "0.3", "0.5"};
inline constexpr int kReportTolerance = 1;  // 0.2, the default convergence tolerance

// What the report needs of one solve. Solutions themselves are not kept: 40,000 of them
// would stream tens of MiB through the caches the density functions live in and slow the
// very solves being timed.
struct Record {
  int map = 0;
  int target = 0;  // index in the workload's targets
  double error = 0.0;
  bool collision_free = false;
  double us = 0.0;
  Verdict verdict = Verdict::kNotFound;  // search modes only
};

/// Converged: collision-free within the report tolerance.
inline bool ConvergedAtReport(const Record& r) {
  return r.collision_free && r.error <= kTolerances[kReportTolerance];
}

struct VariantReport {
  std::string name;
  int n = 0;
  double conv_pct[4] = {0, 0, 0, 0};
  double err_all = 0.0;
  double err_conv = 0.0;
  double free_pct = 0.0;
  double med_us = 0.0;
  double p99_us = 0.0;
  double p999_us = 0.0;
  double max_us = 0.0;
  double mean_us = 0.0;
  // Search modes: share of the queries proved unreachable / blocked by obstacles.
  double unreachable_pct = 0.0;
  double blocked_pct = 0.0;
};

VariantReport Summarize(const std::string& name, const std::vector<Record>& records);

/// Table 1 on stdout, with the paper's rows beside densik's.
void PrintTable(const std::vector<VariantReport>& reports, double build_s, size_t density_bytes,
                const Manipulator& manipulator);

/// What the run built besides the reports.
struct RunFacts {
  int maps = 0;
  double build_s = 0.0;
  size_t density_bytes = 0;
  const ReachTable* reach = nullptr;  ///< Null when no search mode ran.
  double reach_build_s = 0.0;
  /// Per map: the obstacle field's preparation (seconds) and its memory (bytes).
  std::vector<double> field_prepare_s = {};
  std::vector<size_t> field_bytes = {};
};

/// The per-map preparation (median and largest time, largest memory) on stdout.
void PrintPreparation(const RunFacts& facts);

/// Per search-mode variant and verdict: how many queries, their median, p99 and max time and
/// their share of the variant's total time (where a tail comes from).
void PrintTimesByVerdict(const std::vector<VariantReport>& reports,
                         const std::map<std::string, std::vector<Record>>& records_by_variant);

nlohmann::json ReportJson(const std::vector<VariantReport>& reports, const Manipulator& manipulator,
                          const RunFacts& facts);

}  // namespace densik::sim
