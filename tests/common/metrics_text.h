// Reading the Prometheus text exposition of densik-server's metrics in tests.
#pragma once

#include <cstdint>
#include <sstream>
#include <string>
#include <vector>

namespace densik::testing {

/// The value of the first sample of metric `name` whose labels contain every one of `labels`
/// (each written as in the exposition, e.g. `code="OK"`); 0 when there is none.
inline double MetricValue(const std::string& exposition, const std::string& name,
                          const std::vector<std::string>& labels = {}) {
  std::istringstream lines(exposition);
  std::string line;
  while (std::getline(lines, line)) {
    if (!line.starts_with(name)) continue;
    const char next = line.size() > name.size() ? line[name.size()] : '\0';
    if (next != '{' && next != ' ') continue;  // another metric with this name as its prefix
    bool all = true;
    for (const std::string& label : labels) all = all && line.find(label) != std::string::npos;
    if (all) return std::stod(line.substr(line.rfind(' ') + 1));
  }
  return 0.0;
}

/// densik_requests_total{method=METHOD,code=CODE} (0 when absent).
inline uint64_t RequestCount(const std::string& exposition, const std::string& method,
                             const std::string& code = "OK") {
  return static_cast<uint64_t>(MetricValue(exposition, "densik_requests_total",
                                           {"method=\"" + method + "\"", "code=\"" + code + "\""}));
}

}  // namespace densik::testing
