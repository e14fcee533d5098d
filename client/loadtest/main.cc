// densik-loadtest: measures densik-server like ghz.
//
// Closed loop: --concurrency N calls in flight, each completion issuing the next. Open loop
// (--rate QPS): calls are due at fixed intervals and each latency runs from the time the call
// was due, not from when it was sent, so that a stalled server cannot hide behind a stalled
// client (coordinated omission); --concurrency then caps the calls in flight. Warm-up calls
// are made first and not counted. Every run is bounded in count and in time.
//
// The measured calls are prebuilt requests sent through the client library's recovering path,
// as users' calls are: a MAP_NOT_FOUND uploads the map, UNAVAILABLE (a server restarting) is
// retried until the call's deadline. A recovered call counts as OK; the report counts the
// recoveries. --compare-recovery measures the path without recovery beside it.
//
// --paths (with --method stream) plays a controller's paths instead of targets: each path on a
// stream of its own, the arm moving to every converged answer (path_follower.h), bounded by
// --requests (waypoints), --duration and --time-limit. The report adds convergence, switches
// per converged step recounted from the returned states, and the time per waypoint.
#include <absl/synchronization/mutex.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "config.h"
#include "densik/client.h"
#include "densik/io/map_file.h"
#include "densik/map_io.h"
#include "densik/wire/option_names.h"
#include "grid_source.h"
#include "measure.h"
#include "report.h"
#include "tls_flags.h"
#include "workload.h"

namespace {

using densik::loadtest::Config;
using densik::loadtest::PhaseResult;
using densik::loadtest::Workload;
using nlohmann::json;

// "2,2,1,...": integers separated by commas (the server checks their count and ranges).
// @throws CLI::ValidationError naming --current
std::vector<int> ParseStates(const std::string& text) {
  std::vector<int> states;
  for (size_t at = 0; at <= text.size();) {
    const size_t comma = std::min(text.find(',', at), text.size());
    const std::string state = text.substr(at, comma - at);
    int value = 0;
    const auto [end, error] = std::from_chars(state.data(), state.data() + state.size(), value);
    if (state.empty() || error != std::errc() || end != state.data() + state.size()) {
      throw CLI::ValidationError(
          "--current", "'" + state + "' in '" + text + "' is not an integer state (e.g. 2,2,1)");
    }
    states.push_back(value);
    at = comma + 1;
  }
  return states;
}

// The present configuration, the objective and the paths a stream follows.
void AddPathFlags(CLI::App& app, Config& config) {
  app.add_option_function<std::string>(
         "--current", [&config](const std::string& text) { config.current = ParseStates(text); },
         "the arm's present states, one integer per module, base first (e.g. 2,2,1,...): "
         "every request's current_states (with --paths: where each path starts)")
      ->type_name("INT,...");
  app.add_option("--objective", config.objective,
                 "fewest-switches: the answer that changes the fewest modules from the present "
                 "states (needs --current or --paths)")
      ->capture_default_str()
      ->check(CLI::IsMember({"unspecified", "fewest-switches"}));
  auto* paths = app.add_option("--paths", config.paths_file,
                               "with --method stream: play the paths of this CSV "
                               "(path,step,x,y,theta), stream c taking paths c, c + N, ...")
                    ->check(CLI::ExistingFile);
  app.add_option("--max-paths", config.max_paths, "the first N paths of --paths only")
      ->check(CLI::PositiveNumber)
      ->needs(paths);
  app.add_flag("--follow", config.follow,
               "with --paths: the server follows the arm (SolveRequest.follow); without it every "
               "request names the present states itself")
      ->needs(paths);
}

// The combinations the flags alone cannot express. @throws CLI::ValidationError
void CheckFlags(const Config& config) {
  const bool paths = !config.paths_file.empty();
  if (!paths && config.requests == 0 && config.duration_s == 0) {
    throw CLI::ValidationError("--requests or --duration", "one of them is required");
  }
  if (paths && config.method != "stream") {
    throw CLI::ValidationError("--paths", "needs --method stream");
  }
  if (paths && (config.rate > 0 || config.compare_ping)) {
    throw CLI::ValidationError("--paths", "plays a closed loop alone: no --rate, --compare-ping");
  }
  if (config.objective == "fewest-switches" && !paths && config.current.empty()) {
    throw CLI::ValidationError("--objective fewest-switches", "needs --current or --paths");
  }
}

void AddFlags(CLI::App& app, Config& config) {
  app.add_option("--server", config.server, "gRPC target")->capture_default_str();
  app.add_option("--method", config.method, "the call to load")
      ->capture_default_str()
      ->check(CLI::IsMember({"solve", "ping", "batch", "stream"}));
  app.add_option("--connections", config.connections,
                 "connections the calls are spread over, one client each (as from that many "
                 "controllers)")
      ->capture_default_str()
      ->check(CLI::Range(1, 64));
  app.add_option("--concurrency", config.concurrency,
                 "calls in flight (closed loop) or at most in flight (open loop)")
      ->capture_default_str()
      ->check(CLI::Range(1, 1024));
  auto* requests =
      app.add_option("--requests", config.requests, "measured calls")->check(CLI::PositiveNumber);
  auto* duration = app.add_option("--duration", config.duration_s, "measured seconds")
                       ->check(CLI::PositiveNumber);
  requests->excludes(duration);
  app.add_option("--rate", config.rate, "open loop: calls per second (0: closed loop)")
      ->check(CLI::NonNegativeNumber);
  auto* map = app.add_option("--map", config.map_file, "obstacles by map_id (map_server YAML)")
                  ->check(CLI::ExistingFile);
  auto* map_inline =
      app.add_option("--map-inline", config.map_inline_file, "obstacles sent inline (YAML)")
          ->check(CLI::ExistingFile);
  auto* circles = app.add_option("--circles", config.circles,
                                 "obstacles by map_id: a random field of N circles")
                      ->check(CLI::NonNegativeNumber);
  app.add_flag("--unknown-free", config.unknown_free,
               "cells the map marks unknown are free (default: occupied)");
  map->excludes(map_inline)->excludes(circles);
  map_inline->excludes(circles);
  app.add_option("--seed", config.seed, "seed of the circle field")->capture_default_str();
  app.add_option("--targets", config.targets_file,
                 "targets CSV x,y,theta (default: the paper's 20 x 14 x 30 grid)")
      ->check(CLI::ExistingFile);
  app.add_option("--warmup", config.warmup, "unmeasured calls before each phase")
      ->capture_default_str()
      ->check(CLI::NonNegativeNumber);
  app.add_option("--batch-size", config.batch_size, "targets per SolveBatch")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--preset", config.preset,
                 "search preset of every solve: fast (the paper's greedy pass), balanced, exact "
                 "or server (the server's default)")
      ->capture_default_str()
      ->check(CLI::IsMember([] {
        std::vector<std::string> names = densik::wire::SearchPresetNames();
        names.push_back("server");
        return names;
      }()));
  app.add_option("--avoidance", config.avoidance, "NONE, A, AB or ABC")
      ->capture_default_str()
      ->check(CLI::IsMember(densik::wire::AvoidanceNames()));
  app.add_option("--timeout", config.timeout_s, "deadline of each call, seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--time-limit", config.time_limit_s, "hard bound on each phase, seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-requests", config.max_requests, "hard bound on calls with --duration")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--bins", config.bins, "histogram bars")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_option("--json", config.json_file, "write every figure as JSON");
  app.add_option("--svg", config.svg_file, "write the latency by percentile (log scale) as SVG");
  app.add_flag("--compare-ping", config.compare_ping,
               "measure Ping the same way in the same run and report the ratios");
  app.add_flag("--compare-recovery", config.compare_recovery,
               "solve, batch: measure the prebuilt calls without recovery the same way in the "
               "same run and report the ratios");
  app.add_option("--rounds", config.rounds,
                 "with --compare-ping or --compare-recovery: alternate between the phases in this "
                 "many slices")
      ->capture_default_str()
      ->check(CLI::Range(1, 1000));
  app.add_flag("--quiet", config.quiet, "no progress line");
  AddPathFlags(app, config);
}

// Exit codes: 1 a local file, 2 usage, 3 no server, 4 failed calls.
int Fail(int code, const std::string& message) {
  std::cerr << "densik-loadtest: " << message << "\n";
  return code;
}

// The obstacles of --map, --map-inline or --circles, if any.
std::optional<densik::OccupancyGrid> LoadGrid(const Config& config) {
  const densik::io::MapLoadOptions options{.unknown_free = config.unknown_free};
  if (!config.map_file.empty()) return densik::io::LoadMapServerMap(config.map_file, options);
  if (!config.map_inline_file.empty()) {
    return densik::io::LoadMapServerMap(config.map_inline_file, options);
  }
  if (config.circles >= 0) return densik::tools::CircleFieldGrid(config.circles, config.seed);
  return std::nullopt;
}

// The clients, settings, map and targets of every phase. @throws std::exception on a file
// that cannot be read.
void SetUpWorkload(const Config& config, const densik::tools::TlsFlags& tls, Workload& w,
                   std::optional<densik::OccupancyGrid>& grid) {
  densik::ClientOptions client_options;
  client_options.timeout = std::chrono::milliseconds(static_cast<int64_t>(config.timeout_s * 1e3));
  client_options.tls = tls.Load();
  // Clients of one target share a connection unless each keeps its own.
  client_options.own_connections = config.connections > 1;
  // Calls ride out a server restart within their deadline (see densik::Client).
  client_options.wait_for_ready = true;
  client_options.retry.until_deadline = true;
  for (int k = 0; k < config.connections; ++k) {
    w.clients.push_back(std::make_unique<densik::Client>(config.server, client_options));
  }
  w.batch_size = config.batch_size;
  w.timeout = std::chrono::duration<double>(config.timeout_s);
  w.settings.avoidance = densik::wire::AvoidanceFromName(config.avoidance);
  w.settings.preset = densik::wire::SearchPresetFromName(config.preset);
  w.settings.current_states = config.current;
  if (config.objective == "fewest-switches")
    w.settings.objective = densik::v1::OBJECTIVE_FEWEST_SWITCHES;
  if (!config.paths_file.empty()) {
    w.paths = densik::LoadPathsCsv(config.paths_file);
    if (config.max_paths > 0 && w.paths.size() > static_cast<size_t>(config.max_paths)) {
      w.paths.resize(static_cast<size_t>(config.max_paths));
    }
  }
  grid = LoadGrid(config);
  w.targets = config.targets_file.empty() ? densik::tools::PaperTargets()
                                          : densik::LoadTargetsCsv(config.targets_file);
  if (grid) {
    w.map =
        densik::ObstacleMap(*grid, config.map_inline_file.empty() ? densik::MapTransfer::kById
                                                                  : densik::MapTransfer::kInline);
    w.targets = densik::tools::FreeTargets(w.targets, *grid);
  }
}

// Fails early and clearly when there is no server, and registers the map so that no measured
// call pays for the upload. Returns 0 or the exit code.
int PrepareServer(const Config& config, const Workload& w, bool has_map) {
  const densik::Deadline ready = std::chrono::system_clock::now() +
                                 std::chrono::duration_cast<std::chrono::system_clock::duration>(
                                     std::chrono::duration<double>(config.timeout_s));
  for (const auto& c : w.clients) {
    if (!c->WaitUntilServing(ready)) return Fail(3, config.server + " is not SERVING");
  }
  if (!has_map || w.map.transfer() != densik::MapTransfer::kById) return 0;
  densik::Client& client = *w.clients.front();
  const densik::PutMapResult put = client.PutObstacleMap(w.map);
  if (!put.ok()) return Fail(4, "PutObstacleMap failed: " + put.status.error_message());
  // Behind round_robin the upload reached one backend only. A few solves through the
  // client's own path (which uploads on NOT_FOUND) stock every backend it cycles through,
  // so that the measured prebuilt requests find the map wherever they land.
  constexpr int kStockingSolves = 32;
  for (int k = 0; k < kStockingSolves; ++k) {
    const densik::SolveResult r = client.Solve(densik::Pose2(1.0, 0.0, 0.0), w.map);
    if (!r.status.ok()) {
      return Fail(4, "Solve while registering the map failed: " + r.status.error_message());
    }
  }
  return 0;
}

std::string LoopDescription(const Config& config) {
  const std::string loop =
      config.rate > 0 ? "open loop at " + std::to_string(config.rate) + " calls/s, at most " +
                            std::to_string(config.concurrency) + " in flight"
                      : "closed loop, " + std::to_string(config.concurrency) + " in flight";
  const std::string over =
      config.connections > 1 ? ", over " + std::to_string(config.connections) + " connections" : "";
  return loop + over;
}

// The phases besides the measured one, with their ratios.
struct Comparisons {
  const PhaseResult* ping = nullptr;
  json ping_ratios;
  const PhaseResult* unrecovered = nullptr;
  json unrecovered_ratios;
};

// The JSON report: the measured phase, the run's parameters and the comparisons.
json RunJson(const Config& config, const Workload& w, bool has_map, const PhaseResult& main_phase,
             const Comparisons& other) {
  const PhaseResult* ping = other.ping;
  json out = densik::loadtest::PhaseJson(main_phase);
  out["server"] = config.server;
  out["concurrency"] = config.concurrency;
  out["connections"] = config.connections;
  out["rate"] = config.rate;
  out["loop"] = config.rate > 0 ? "open" : "closed";
  out["warmup"] = config.warmup;
  if (ping || other.unrecovered) out["rounds"] = config.rounds;
  if (config.method == "batch") out["batch_size"] = config.batch_size;
  out["objective"] = config.objective;
  if (!config.current.empty()) out["current"] = config.current;
  if (!config.paths_file.empty()) {
    out["paths_file"] = config.paths_file;
    out["follow"] = config.follow;
  }
  if (has_map) {
    out["map_id"] = w.map.id();
    out["map_transfer"] = w.map.transfer() == densik::MapTransfer::kById ? "map_id" : "inline";
  }
  if (ping) {
    out["ping"] = densik::loadtest::PhaseJson(*ping);
    out["ratio"] = other.ping_ratios;
  }
  if (other.unrecovered) {
    out["unrecovered"] = densik::loadtest::PhaseJson(*other.unrecovered);
    out["ratio_to_unrecovered"] = other.unrecovered_ratios;
  }
  return out;
}

bool WriteFile(const std::string& path, const std::string& content) {
  std::ofstream file(path);
  file << content;
  if (!file) std::cerr << "densik-loadtest: cannot write " << path << "\n";
  return static_cast<bool>(file);
}

int Run(const Config& config, const densik::tools::TlsFlags& tls) {
  Workload w;
  std::optional<densik::OccupancyGrid> grid;
  try {
    SetUpWorkload(config, tls, w, grid);
  } catch (const std::exception& e) {
    return Fail(1, e.what());
  }
  if (w.targets.empty()) return Fail(1, "no target (all lie in occupied cells?)");
  if (!config.paths_file.empty() && w.paths.empty()) return Fail(1, "no path in --paths");
  w.BuildRequests(config.method);
  if (const int code = PrepareServer(config, w, grid.has_value()); code != 0) return code;

  std::vector<std::string> methods{config.method};
  const bool unrecovered = config.compare_recovery && w.RecoveringMethod(config.method);
  if (unrecovered) methods.push_back(config.method + densik::loadtest::kUnrecoveredSuffix);
  if (config.compare_ping && config.method != "ping") methods.push_back("ping");
  const std::vector<PhaseResult> phases = densik::loadtest::Measure(methods, w, config);
  const PhaseResult& main_phase = phases[0];
  Comparisons other;
  if (unrecovered) other.unrecovered = &phases[1];
  if (methods.back() == "ping" && phases.size() > 1) other.ping = &phases.back();

  densik::loadtest::PrintPhase(main_phase, "Summary: " + config.method + " on " + config.server +
                                               " (" + LoopDescription(config) + ")");
  const std::string alternating =
      ", same run, same load (alternating in " + std::to_string(config.rounds) + " rounds)";
  if (other.unrecovered) {
    densik::loadtest::PrintPhase(*other.unrecovered,
                                 "The same calls without recovery" + alternating);
    other.unrecovered_ratios =
        densik::loadtest::PrintRatios(main_phase, *other.unrecovered, other.unrecovered->method);
  }
  if (other.ping) {
    densik::loadtest::PrintPhase(*other.ping, "Ping" + alternating);
    other.ping_ratios = densik::loadtest::PrintPingRatios(main_phase, *other.ping);
  }
  std::fflush(stdout);
  if (!config.json_file.empty() &&
      !WriteFile(config.json_file,
                 RunJson(config, w, grid.has_value(), main_phase, other).dump(2) + "\n")) {
    return 1;
  }
  std::vector<const PhaseResult*> shown;
  for (const PhaseResult& p : phases) shown.push_back(&p);
  if (!config.svg_file.empty() &&
      !WriteFile(config.svg_file, densik::loadtest::LatencyFigureSvg(shown))) {
    return 1;
  }
  for (const PhaseResult& p : phases) {
    if (p.errors != 0) return 4;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // As in densik-server: Debian's Abseil keeps absl::Mutex's deadlock detector on, a cost on
  // every lock gRPC takes that would load this machine's cores beside the server under test.
  absl::SetMutexDeadlockDetectionMode(absl::OnDeadlockCycle::kIgnore);
  Config config;
  densik::tools::TlsFlags tls;
  CLI::App app{"densik-loadtest: latency and throughput of densik-server"};
  AddFlags(app, config);
  densik::tools::AddTlsFlags(app, tls);
  try {
    app.parse(argc, argv);
    CheckFlags(config);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  return Run(config, tls);
}
