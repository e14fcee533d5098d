// densik-server: the gRPC inverse-kinematics service.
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
#include <stdexcept>
#include <stop_token>
#include <string>
#include <thread>

#include "densik/reach.h"
#include "densik/search.h"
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

// Everything the flags set: the server's configuration and the process's own settings.
struct ServerOptions {
  densik::server::ServerConfig config;
  std::string log_level = "info";
  double drain_seconds = 10.0;
  bool no_reflection = false;
  int malloc_arenas = 2;
  int search_helpers = -1;  // -1: the core's default (one per core but one)
  std::string default_preset = "balanced";
};

void AddFlags(CLI::App& app, ServerOptions& o) {
  app.add_option("--listen", o.config.listen, "gRPC address HOST:PORT (port 0: any free port)")
      ->capture_default_str();
  app.add_option("--threads", o.config.threads,
                 "worker threads for SolveBatch and the density build (0: one per core)")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--cache-dir", o.config.cache_dir,
                 "folder of the density cache and of the registered obstacle maps (maps/), kept "
                 "across restarts (empty: densities built at every start, maps in memory only)");
  app.add_option("--map-cache-bytes", o.config.map_cache_bytes,
                 "bound on the memory of registered obstacle maps and their prepared fields")
      ->capture_default_str();
  app.add_option("--map-disk-bytes", o.config.map_disk_bytes,
                 "bound on the registered obstacle maps kept in --cache-dir/maps (least recently "
                 "used removed first; 0: maps in memory only)")
      ->capture_default_str();
  app.add_option("--max-message-bytes", o.config.max_message_bytes,
                 "largest request or response message")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-batch", o.config.limits.max_batch, "most targets in one SolveBatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-streams", o.config.limits.max_streams,
                 "most SolveStream calls open at once; one more is refused (RESOURCE_EXHAUSTED)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-grid-cells", o.config.limits.max_grid_cells,
                 "largest occupancy grid, in cells (also bounds the grid padded for sectors)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--default-preset", o.default_preset,
                 "search preset of requests that name none: fast (the paper's greedy pass), "
                 "balanced or exact (docs/BENCHMARKS.md, Search modes)")
      ->capture_default_str()
      ->check(CLI::IsMember({"fast", "balanced", "exact"}));
  app.add_option("--time-budget-ms", o.config.limits.default_time_budget_ms,
                 "time budget of a search whose request sets none (also bounded by its deadline)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-time-budget-ms", o.config.limits.max_time_budget_ms,
                 "largest time budget a request may ask for (more: RESOURCE_EXHAUSTED)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--manipulators", o.config.manipulators,
                 "built-in manipulators to hold (paper-P, 2 <= P <= 32); the first is the "
                 "default unless --default-manipulator says otherwise; with --manipulator-file "
                 "and without this flag, none")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--manipulator-file", o.config.manipulator_files,
                 "a manipulator description file (YAML, docs/MANIPULATORS.md) whose arm to "
                 "hold too (repeatable); the first file's arm is the default when no built-in "
                 "one is held");
  app.add_option("--default-manipulator", o.config.default_manipulator,
                 "name of the default manipulator (of requests that name none)");
  app.add_option("--max-density-bytes", o.config.max_density_bytes,
                 "largest estimated memory of the densities of one --manipulator-file arm; a "
                 "larger grid is refused before anything is built")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical or off")
      ->capture_default_str()
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "critical", "off"}));
  app.add_option("--metrics", o.config.metrics_listen,
                 "Prometheus endpoint serving /metrics (empty: none); a bare PORT binds 127.0.0.1, "
                 "all interfaces take an explicit 0.0.0.0:PORT or [::]:PORT")
      ->capture_default_str();
  app.add_flag("--no-reflection", o.no_reflection, "turn gRPC server reflection off");
  app.add_option("--tls-cert", o.config.tls.cert_file,
                 "TLS: the server's certificate chain (PEM); needs --tls-key");
  app.add_option("--tls-key", o.config.tls.key_file, "TLS: the server's private key (PEM)");
  app.add_option("--tls-client-ca", o.config.tls.client_ca_file,
                 "mutual TLS: require client certificates signed by these CA(s) (PEM)");
  app.add_option("--drain-seconds", o.drain_seconds,
                 "on SIGINT/SIGTERM, how long in-flight calls may take to finish")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--search-helpers", o.search_helpers,
                 "helper threads that exact searches running over 2 ms may take, at most at once "
                 "in the server (-1: one per core but one; 0: none, for throughput over latency)")
      ->capture_default_str()
      ->check(CLI::Range(-1, 1024));
  app.add_option("--malloc-arenas", o.malloc_arenas,
                 "glibc malloc arenas, with fixed trim and mmap thresholds (0: glibc's defaults); "
                 "keeps the resident memory of a long-running server from creeping up")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
}

// The configuration the flags describe. @throws std::invalid_argument on flags that contradict
// each other.
densik::server::ServerConfig ConfigOf(const ServerOptions& o) {
  densik::server::ServerConfig config = o.config;
  config.reflection = !o.no_reflection;
  config.limits.default_preset = o.default_preset == "fast"       ? densik::SearchPreset::kFast
                                 : o.default_preset == "balanced" ? densik::SearchPreset::kBalanced
                                                                  : densik::SearchPreset::kExact;
  if (config.limits.default_time_budget_ms > config.limits.max_time_budget_ms) {
    throw std::invalid_argument("--time-budget-ms exceeds --max-time-budget-ms");
  }
  return config;
}

// Before any thread starts. glibc's defaults give every contending thread an arena that keeps
// its high-water mark resident, and let freed memory stay resident; fixed thresholds bound both,
// set high enough that a SolveBatch answer comes from the heap rather than a fresh mapping per
// call (docs/BENCHMARKS.md has the measurements).
void TuneMalloc(int arenas) {
  constexpr int kMallocMmapThreshold = 8 << 20;
  constexpr int kMallocTrimThreshold = 16 << 20;
  if (arenas <= 0) return;
  mallopt(M_ARENA_MAX, arenas);
  mallopt(M_MMAP_THRESHOLD, kMallocMmapThreshold);
  mallopt(M_TRIM_THRESHOLD, kMallocTrimThreshold);
}

// Signals are taken synchronously by sigwait; blocked before any thread starts so that every
// thread inherits the mask.
sigset_t BlockShutdownSignals() {
  sigset_t signals;
  sigemptyset(&signals);
  sigaddset(&signals, SIGINT);
  sigaddset(&signals, SIGTERM);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  return signals;
}

void LogServing(const densik::server::Server& server, double ready_s) {
  const densik::server::ServerConfig& config = server.config();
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
      manipulators, config.threads,
      config.metrics_listen.empty() ? std::string("off")
                                    : fmt::format("http://{}/metrics (port {})",
                                                  config.metrics_listen, server.metrics_port()),
      config.reflection ? "on" : "off", MiB(ResidentBytes()));
}

// The search modes' reachability tables: built while serving (searches prune by distance alone
// until then), so that they never delay start-up or a signal (a signal cancels a build still
// running).
std::jthread StartReachBuilder(densik::server::Server& server) {
  return std::jthread([&server](std::stop_token stop) {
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
}

double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Starts, serves until SIGINT or SIGTERM, drains and stops.
void Serve(const densik::server::ServerConfig& config, double drain_seconds,
           const sigset_t& signals) {
  const auto start = std::chrono::steady_clock::now();
  densik::server::Server server(config);
  server.Start();
  spdlog::info(
      "densik-server {} listening on {} (port {}, {}), health NOT_SERVING until the "
      "densities are resident",
      DENSIK_VERSION, config.listen, server.port(),
      densik::server::TransportDescription(config.tls));
  server.LoadDensities();
  LogServing(server, SecondsSince(start));
  std::jthread reach_builder = StartReachBuilder(server);

  int signal_number = 0;
  sigwait(&signals, &signal_number);
  spdlog::info("{} received: draining for up to {} s", strsignal(signal_number), drain_seconds);
  const auto drain_start = std::chrono::steady_clock::now();
  reach_builder.request_stop();  // the build gives the drain its CPU back at once
  server.Shutdown(std::chrono::milliseconds(static_cast<int64_t>(drain_seconds * 1000)));
  reach_builder.join();
  spdlog::info("densik-server stopped after draining for {:.3f} s", SecondsSince(drain_start));
}

int Run(const ServerOptions& o) {
  TuneMalloc(o.malloc_arenas);
  if (o.search_helpers >= 0) densik::SetSearchHelperLimit(o.search_helpers);
  densik::server::ServerConfig config;
  try {
    config = ConfigOf(o);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "densik-server: %s\n", e.what());
    return 2;
  }
  spdlog::set_level(spdlog::level::from_str(o.log_level));
  const sigset_t signals = BlockShutdownSignals();
  try {
    Serve(config, o.drain_seconds, signals);
  } catch (const std::exception& e) {
    spdlog::critical("densik-server: {}", e.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Debian builds Abseil without NDEBUG, which leaves absl::Mutex's deadlock detector on: every
  // lock gRPC takes then updates a global lock graph under a global lock. A debugging aid, off
  // in a production process.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  CLI::App app{"densik-server: inverse kinematics of discretely-actuated manipulators over gRPC"};
  ServerOptions options;
  AddFlags(app, options);
  CLI11_PARSE(app, argc, argv);
  // Arms from files replace the built-in default unless built-in ones are asked for too.
  if (app.count("--manipulators") == 0 && !options.config.manipulator_files.empty()) {
    options.config.manipulators.clear();
  }
  return Run(options);
}
