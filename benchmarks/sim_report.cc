#include "sim_report.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>

namespace densik::sim {

namespace {

// The paper's Table 1 (17 modules, Pentium IV 3 GHz), for comparison.
struct PaperRow {
  const char* variant;
  double convergence_pct;
  double mean_seconds;
  double mean_error;
};
constexpr PaperRow kPaperTable[] = {
    {"A", 33.8, 0.0928, 0.182}, {"AB", 32.8, 0.0933, 0.168}, {"ABC", 32.1, 0.0936, 0.167}};

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(rank));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (rank - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

int64_t PeakRssBytes() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoll(line.substr(6)) * 1024;
  }
  return 0;
}

void PrintPaperComparison(const std::vector<VariantReport>& reports) {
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

VariantReport Summarize(const std::string& name, const std::vector<Record>& records) {
  VariantReport r;
  r.name = name;
  r.n = static_cast<int>(records.size());
  if (records.empty()) return r;
  std::vector<double> times_us;
  times_us.reserve(records.size());
  int converged_at_report = 0, free = 0, unreachable = 0, blocked = 0;
  int converged[4] = {0, 0, 0, 0};
  double err_sum = 0.0, err_conv_sum = 0.0, time_sum = 0.0;
  for (const Record& s : records) {
    times_us.push_back(s.us);
    time_sum += s.us;
    err_sum += s.error;
    free += s.collision_free;
    unreachable += s.verdict == Verdict::kUnreachable;
    blocked += s.verdict == Verdict::kBlocked;
    for (int t = 0; t < 4; ++t) converged[t] += s.collision_free && s.error <= kTolerances[t];
    if (ConvergedAtReport(s)) {
      ++converged_at_report;
      err_conv_sum += s.error;
    }
  }
  const double n = static_cast<double>(records.size());
  for (int t = 0; t < 4; ++t) r.conv_pct[t] = 100.0 * converged[t] / n;
  r.err_all = err_sum / n;
  r.err_conv = converged_at_report ? err_conv_sum / converged_at_report : 0.0;
  r.free_pct = 100.0 * free / n;
  r.unreachable_pct = 100.0 * unreachable / n;
  r.blocked_pct = 100.0 * blocked / n;
  r.med_us = Percentile(times_us, 0.5);
  r.p99_us = Percentile(times_us, 0.99);
  r.p999_us = Percentile(times_us, 0.999);
  r.max_us = Percentile(times_us, 1.0);
  r.mean_us = time_sum / n;
  return r;
}

void PrintTable(const std::vector<VariantReport>& reports, double build_s, size_t density_bytes,
                const Manipulator& manipulator) {
  std::printf("densik-sim: %s, %d modules, density build %.3f s, %.1f MiB\n",
              manipulator.name().c_str(), manipulator.num_modules(), build_s,
              static_cast<double>(density_bytes) / (1024.0 * 1024.0));
  std::printf("%-11s %6s %8s %8s %8s %8s %8s %8s %7s %9s %9s %10s %10s %9s %7s %7s\n", "variant",
              "n", "conv0.1", "conv0.2", "conv0.3", "conv0.5", "err_all", "err_conv", "free%",
              "med_us", "p99_us", "p99.9_us", "max_us", "mean_us", "unrch%", "blckd%");
  for (const VariantReport& r : reports) {
    std::printf(
        "%-11s %6d %7.2f%% %7.2f%% %7.2f%% %7.2f%% %8.4f %8.4f %6.2f%% %9.2f %9.2f %10.2f %10.2f "
        "%9.2f %6.2f%% %6.2f%%\n",
        r.name.c_str(), r.n, r.conv_pct[0], r.conv_pct[1], r.conv_pct[2], r.conv_pct[3], r.err_all,
        r.err_conv, r.free_pct, r.med_us, r.p99_us, r.p999_us, r.max_us, r.mean_us,
        r.unreachable_pct, r.blocked_pct);
  }
  PrintPaperComparison(reports);
}

void PrintPreparation(const RunFacts& facts) {
  if (facts.field_prepare_s.empty()) return;
  std::vector<double> times = facts.field_prepare_s;
  std::sort(times.begin(), times.end());
  const size_t bytes = *std::max_element(facts.field_bytes.begin(), facts.field_bytes.end());
  std::printf("per-map preparation (obstacle field): median %.2f ms, max %.2f ms, max %.2f MiB\n",
              1e3 * times[times.size() / 2], 1e3 * times.back(),
              static_cast<double>(bytes) / (1024.0 * 1024.0));
}

void PrintTimesByVerdict(const std::vector<VariantReport>& reports,
                         const std::map<std::string, std::vector<Record>>& records_by_variant) {
  std::printf("%-12s %-12s %7s %8s %10s %10s %10s %7s\n", "variant", "verdict", "n", "share%",
              "med_us", "p99_us", "max_us", "time%");
  const Verdict verdicts[] = {Verdict::kConverged, Verdict::kNotFound, Verdict::kUnreachable,
                              Verdict::kBlocked};
  for (const VariantReport& report : reports) {
    const std::vector<Record>& records = records_by_variant.at(report.name);
    double total_us = 0.0;
    for (const Record& r : records) total_us += r.us;
    for (const Verdict verdict : verdicts) {
      std::vector<double> times;
      double sum = 0.0;
      for (const Record& r : records) {
        if (r.verdict != verdict) continue;
        times.push_back(r.us);
        sum += r.us;
      }
      if (times.empty() || total_us <= 0.0) continue;
      std::printf("%-12s %-12s %7zu %7.2f%% %10.2f %10.2f %10.2f %6.1f%%\n", report.name.c_str(),
                  std::string(VerdictName(verdict)).c_str(), times.size(),
                  100.0 * static_cast<double>(times.size()) / static_cast<double>(records.size()),
                  Percentile(times, 0.5), Percentile(times, 0.99), Percentile(times, 1.0),
                  100.0 * sum / total_us);
    }
  }
}

nlohmann::json ReportJson(const std::vector<VariantReport>& reports, const Manipulator& manipulator,
                          const RunFacts& facts) {
  nlohmann::json j;
  j["manipulator"] = manipulator.name();
  j["modules"] = manipulator.num_modules();
  j["maps"] = facts.maps;
  j["build_s"] = facts.build_s;
  j["density_bytes"] = facts.density_bytes;
  if (facts.reach != nullptr) {
    j["reach_build_s"] = facts.reach_build_s;
    j["reach_bytes"] = facts.reach->memory_bytes();
  }
  j["peak_rss_bytes"] = PeakRssBytes();
  j["field_prepare_s"] = facts.field_prepare_s;
  j["field_bytes"] = facts.field_bytes;
  for (const VariantReport& r : reports) {
    nlohmann::json v;
    for (int t = 0; t < 4; ++t) v["conv"][kToleranceNames[t]] = r.conv_pct[t];
    v["err_all"] = r.err_all;
    v["err_conv"] = r.err_conv;
    v["free_pct"] = r.free_pct;
    v["med_us"] = r.med_us;
    v["p99_us"] = r.p99_us;
    v["p999_us"] = r.p999_us;
    v["max_us"] = r.max_us;
    v["mean_us"] = r.mean_us;
    v["n"] = r.n;
    v["unreachable_pct"] = r.unreachable_pct;
    v["blocked_pct"] = r.blocked_pct;
    j["variants"][r.name] = v;
  }
  return j;
}

}  // namespace densik::sim
