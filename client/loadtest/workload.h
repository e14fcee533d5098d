// The workload shared by every phase of densik-loadtest (clients, map, settings, targets,
// prebuilt requests), the issuer of each unary method's calls, and the SolveStream callers.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "densik/client.h"
#include "loops.h"

namespace densik::loadtest {

// The suffix of a phase whose calls go through the prebuilt path without recovery (what
// densik-loadtest measured before its calls recovered), for --compare-recovery.
inline constexpr const char* kUnrecoveredSuffix = " (no recovery)";
/// `phase` without kUnrecoveredSuffix: the method it loads.
std::string MethodOf(const std::string& phase);

// The workload shared by every phase.
struct Workload {
  // One client per connection; call i goes over clients[i % size].
  std::vector<std::unique_ptr<densik::Client>> clients;
  densik::Client& ClientOf(int64_t i) const {
    return *clients[static_cast<size_t>(i) % clients.size()];
  }
  densik::ObstacleMap map;
  // The same map, shared by every recovering call (uploaded on MAP_NOT_FOUND).
  std::shared_ptr<const densik::ObstacleMap> shared_map;
  densik::SolveSettings settings;
  std::vector<densik::Pose2> targets;
  /// --paths: the waypoints of each path, in order (SolveStream plays them instead of targets).
  std::vector<std::vector<densik::Pose2>> paths;
  int batch_size = 1000;
  std::chrono::duration<double> timeout{10};

  densik::Deadline Deadline() const {
    return std::chrono::system_clock::now() +
           std::chrono::duration_cast<std::chrono::system_clock::duration>(timeout);
  }
  const densik::Pose2& Target(int64_t i) const {
    return targets[static_cast<size_t>(i) % targets.size()];
  }

  // Requests built once, so that the load generator takes little CPU from a server on the same
  // machine: one Solve per target, and consecutive slices of the targets for SolveBatch.
  std::vector<std::shared_ptr<const densik::v1::SolveRequest>> solve_requests;
  std::vector<std::shared_ptr<const densik::v1::SolveBatchRequest>> batch_requests;

  /// The prebuilt requests `method` sends.
  void BuildRequests(const std::string& method);
  /// Whether `method`'s calls go through the library's recovering prebuilt path (solve, batch).
  static bool RecoveringMethod(const std::string& method) {
    return method == "solve" || method == "batch";
  }
};

/// Issues one call of `phase` ("ping", "solve" or "batch", the latter two with
/// kUnrecoveredSuffix for the prebuilt path without recovery) over the workload.
Issuer MakeIssuer(const std::string& phase, const Workload& w);

/// SolveStream: one session per concurrent caller, each a thread sending a target and waiting
/// for its answer. Open loop: caller c sends the calls due at start + (k * N + c) / rate.
void RunStream(const Workload& w, const Config& config, Limits limits, bool open_loop,
               Recorder& recorder);

}  // namespace densik::loadtest
