// densik-server: the gRPC inverse-kinematics service (DESIGN.md sections 5 and 9).
#include <malloc.h>
#include <signal.h>
#include <unistd.h>

#include <absl/synchronization/mutex.h>
#include <google/protobuf/stubs/common.h>
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <stop_token>
#include <string>
#include <thread>

#include "densik/reach.h"
#include "engine.h"
#include "server.h"

namespace {

// Resident set size of this process, in bytes (0 when /proc is unavailable).
size_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  size_t pages_total = 0, pages_resident = 0;
  if (!(statm >> pages_total >> pages_resident)) return 0;
  return pages_resident * static_cast<size_t>(::sysconf(_SC_PAGESIZE));
}

double MiB(size_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

}  // namespace

int main(int argc, char** argv) {
  // Debian builds Abseil without NDEBUG, which leaves absl::Mutex's deadlock detector on: every
  // lock gRPC takes then updates a global lock graph under a global lock (about 6% of the
  // server's CPU in a Solve load, perf). A debugging aid, off in a production process.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  densik::server::ServerConfig config;
  std::string log_level = "info";
  double drain_seconds = 10.0;
  bool no_reflection = false;
  int malloc_arenas = 2;

  CLI::App app{"densik-server: inverse kinematics of discretely-actuated manipulators over gRPC"};
  app.add_option("--listen", config.listen, "gRPC address HOST:PORT (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--threads", config.threads,
                 "worker threads for SolveBatch and the density build (0: one per core)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cache-dir", config.cache_dir,
                 "folder of the density cache (empty: build at every start)");
  app.add_option("--map-cache-bytes", config.map_cache_bytes,
                 "bound on the memory of registered obstacle maps and their prepared fields")
      ->capture_default_str();
  app.add_option("--max-message-bytes", config.max_message_bytes,
                 "largest request or response message")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-batch", config.limits.max_batch, "most targets in one SolveBatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-streams", config.limits.max_streams,
                 "most SolveStream calls open at once; one more is refused (RESOURCE_EXHAUSTED)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-grid-cells", config.limits.max_grid_cells,
                 "largest occupancy grid, in cells (also bounds the grid padded for sectors)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  std::string default_preset = "balanced";
  app.add_option("--default-preset", default_preset,
                 "search preset of requests that name none: fast (the paper's greedy pass), "
                 "balanced or exact (docs/BENCHMARKS.md, Search modes)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "balanced", "exact"}));
  app.add_option("--time-budget-ms", config.limits.default_time_budget_ms,
                 "time budget of a search whose request sets none (also bounded by its deadline)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-time-budget-ms", config.limits.max_time_budget_ms,
                 "largest time budget a request may ask for (more: RESOURCE_EXHAUSTED)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--manipulators", config.manipulators,
                 "manipulators to hold, the first the default (paper-P, 2 <= P <= 32)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_option("--metrics", config.metrics_listen,
                 "Prometheus endpoint serving /metrics (empty: none); a bare PORT binds 127.0.0.1, "
                 "all interfaces take an explicit 0.0.0.0:PORT or [::]:PORT")
      ->capture_default_str();
  app.add_flag("--no-reflection", no_reflection, "turn gRPC server reflection off");
  app.add_option("--tls-cert", config.tls.cert_file,
                 "TLS: the server's certificate chain (PEM); needs --tls-key");
  app.add_option("--tls-key", config.tls.key_file, "TLS: the server's private key (PEM)");
  app.add_option("--tls-client-ca", config.tls.client_ca_file,
                 "mutual TLS: require client certificates signed by these CA(s) (PEM)");
  app.add_option("--drain-seconds", drain_seconds,
                 "on SIGINT/SIGTERM, how long in-flight calls may take to finish")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--malloc-arenas", malloc_arenas,
                 "glibc malloc arenas, with fixed trim and mmap thresholds (0: glibc's defaults); "
                 "keeps the resident memory of a long-running server from creeping up")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);
  // Before any thread starts. With glibc's defaults every thread that allocates under
  // contention gets an arena of its own that keeps its high-water mark resident, and a freed
  // large block raises the trim threshold (up to 64 MiB) so that freed memory stays resident:
  // the soak measured +58% RSS over 300 s (steps of ~11 MiB as gRPC's threads took new arenas),
  // +4% with 2 arenas alone, and a flat RSS with 2 arenas and the thresholds fixed at glibc's
  // initial 128 KiB (heaptrack: no leak; the heap in use stays at ~22 MB).
  // Fixed, but not at 128 KiB: there every SolveBatch answer (about 600 KB per 1000 targets)
  // was mapped and unmapped per call, its pages faulted in afresh and the unmap's TLB
  // shootdowns paid on both cores (page faults and munmap were ~13% of the server's CPU in a
  // batch load). Answers up to kMallocMmapThreshold come from the heap; what freed memory may
  // stay resident at the top of each arena is bounded by kMallocTrimThreshold.
  constexpr int kMallocMmapThreshold = 8 << 20;
  constexpr int kMallocTrimThreshold = 16 << 20;
  if (malloc_arenas > 0) {
    mallopt(M_ARENA_MAX, malloc_arenas);
    mallopt(M_MMAP_THRESHOLD, kMallocMmapThreshold);
    mallopt(M_TRIM_THRESHOLD, kMallocTrimThreshold);
  }
  config.reflection = !no_reflection;
  config.limits.default_preset = default_preset == "fast"       ? densik::SearchPreset::kFast
                                 : default_preset == "balanced" ? densik::SearchPreset::kBalanced
                                                                : densik::SearchPreset::kExact;
  if (config.limits.default_time_budget_ms > config.limits.max_time_budget_ms) {
    std::fprintf(stderr, "densik-server: --time-budget-ms exceeds --max-time-budget-ms\n");
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(log_level));

  // Signals are taken synchronously by sigwait below; block them before any thread starts so
  // that every thread inherits the mask.
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);

  const auto start = std::chrono::steady_clock::now();
  try {
    densik::server::Server server(config);
    server.Start();
    spdlog::info(
        "densik-server {} listening on {} (port {}, {}), health NOT_SERVING until the "
        "densities are resident",
        DENSIK_VERSION, config.listen, server.port(),
        densik::server::TransportDescription(config.tls));
    server.LoadDensities();
    const double ready_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::string manipulators;
    for (const auto& o : server.density_origins()) {
      if (!manipulators.empty()) manipulators += ", ";
      manipulators +=
          fmt::format("{} ({:.1f} MiB densities {} in {:.3f} s)", o.manipulator, MiB(o.bytes),
                      o.from_cache ? "loaded from cache" : "built", o.seconds);
    }
    spdlog::info(
        "densik-server {} SERVING on port {} after {:.3f} s: {}; gRPC {}, protobuf {}; "
        "manipulators: {}; {} worker threads; metrics {}; reflection {}; resident memory "
        "{:.1f} MiB",
        DENSIK_VERSION, server.port(), ready_s, densik::server::TransportDescription(config.tls),
        grpc::Version(), google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION),
        manipulators, server.config().threads,
        server.config().metrics_listen.empty()
            ? std::string("off")
            : fmt::format("http://{}/metrics (port {})", server.config().metrics_listen,
                          server.metrics_port()),
        config.reflection ? "on" : "off", MiB(ResidentBytes()));

    // The search modes' reachability tables: built while serving (searches prune by
    // distance alone until then), so that they never delay start-up or a signal (a signal
    // cancels a build still running).
    std::jthread reach_builder([&server](std::stop_token stop) {
      try {
        const double reach_s = server.BuildReachTables(stop);
        spdlog::info(
            "densik-server: search tables ready after {:.3f} s more; resident memory "
            "{:.1f} MiB",
            reach_s, MiB(ResidentBytes()));
      } catch (const densik::ReachTableCancelled&) {
        spdlog::info("densik-server: search tables not built: shutting down");
      } catch (const std::exception& e) {
        spdlog::error("densik-server: search tables not built ({}); searches prune by distance",
                      e.what());
      }
    });

    int signal_number = 0;
    sigwait(&signals, &signal_number);
    spdlog::info("{} received: draining for up to {} s", strsignal(signal_number), drain_seconds);
    const auto drain_start = std::chrono::steady_clock::now();
    reach_builder.request_stop();  // the build gives the drain its CPU back at once
    server.Shutdown(std::chrono::milliseconds(static_cast<int64_t>(drain_seconds * 1000)));
    reach_builder.join();
    spdlog::info(
        "densik-server stopped after draining for {:.3f} s",
        std::chrono::duration<double>(std::chrono::steady_clock::now() - drain_start).count());
  } catch (const std::exception& e) {
    spdlog::critical("densik-server: {}", e.what());
    return 1;
  }
  return 0;
}
