// densik-cli: one-off calls to densik-server (docs/API.md).
//
//   densik-cli [--server ADDR] [--timeout S] [--json] solve --x X --y Y --theta T
//              [--map FILE.yaml | --circles N --seed S] [--avoidance ABC] [--svg out.svg]
//   densik-cli [--server ADDR] info [--manipulator NAME]
//   densik-cli [--server ADDR] health
//   densik-cli [--server ADDR] put-map FILE.yaml
//   TLS: [--tls-ca CA.pem] [--tls-cert CLIENT.pem --tls-key CLIENT.key] [--tls-server-name N]
//
// Exit codes: 0 success, 1 a local file could not be read or written, 2 usage, 3 the server is
// unavailable (or the deadline passed, or it is not SERVING), 4 the server answered an error.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "densik/client.h"
#include "densik/io/map_file.h"
#include "densik/map_digest.h"
#include "densik/viz/arm_figure.h"
#include "densik/wire/geometry.h"
#include "densik/wire/option_names.h"
#include "grid_source.h"
#include "tls_flags.h"

namespace {

using nlohmann::json;

enum ExitCode { kOk = 0, kLocalError = 1, kUsage = 2, kUnavailable = 3, kServerError = 4 };

struct GlobalOptions {
  std::string server = "127.0.0.1:50051";
  double timeout_s = 10.0;
  bool json = false;
  densik::tools::TlsFlags tls;
};

// The client's options: TLS from the flags (the files are read here).
densik::ClientOptions ClientOptionsOf(const GlobalOptions& g) {
  densik::ClientOptions options;
  options.tls = g.tls.Load();
  return options;
}

int ExitFor(const grpc::Status& status) {
  switch (status.error_code()) {
    case grpc::StatusCode::OK:
      return kOk;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kUnavailable;
    default:
      return kServerError;
  }
}

// Reports a failed call on stderr (and as JSON on stdout with --json).
int Fail(const GlobalOptions& g, const std::string& what, const grpc::Status& status) {
  std::cerr << "densik-cli: " << what << " failed: " << densik::StatusCodeName(status.error_code())
            << ": " << status.error_message();
  if (status.error_code() == grpc::StatusCode::UNAVAILABLE) {
    std::cerr << " (is densik-server running on " << g.server
              << (g.tls.enabled() ? ", with TLS and a certificate this client trusts?)"
                                  : ", without TLS?)");
  }
  std::cerr << "\n";
  if (g.json) {
    std::cout << json{{"status", densik::StatusCodeName(status.error_code())},
                      {"message", status.error_message()}}
                     .dump(2)
              << "\n";
  }
  return ExitFor(status);
}

json PoseJson(const densik::Pose2& p) { return {{"x", p.x()}, {"y", p.y()}, {"theta", p.theta()}}; }

std::string PoseText(const densik::Pose2& p) {
  char text[96];
  std::snprintf(text, sizeof(text), "x=%.4f y=%.4f theta=%.4f", p.x(), p.y(), p.theta());
  return text;
}

densik::Deadline DeadlineOf(const GlobalOptions& g) {
  return std::chrono::system_clock::now() +
         std::chrono::duration_cast<std::chrono::system_clock::duration>(
             std::chrono::duration<double>(g.timeout_s));
}

constexpr const char* kUnknownFreeHelp =
    "cells the map marks unknown are free (default: occupied, the safe choice for an arm)";

struct SolveArgs {
  double x = 0, y = 0, theta = 0;
  std::string map_file;
  bool unknown_free = false;
  int circles = -1;
  uint64_t seed = 1000;
  bool inline_map = false;
  std::string avoidance = "ABC";
  std::optional<double> tolerance;  // unset: the manipulator's default
  std::vector<double> base;         // empty: the manipulator's; else x, y, theta
  std::string manipulator;
  bool outside_occupied = false;
  std::string svg_file;
  std::string preset;  // empty: the server's default
  std::string mode;    // empty: the preset's
  std::optional<int> beam_width;
  std::optional<int64_t> node_budget;
  std::optional<double> time_budget_ms;
  std::vector<int> current;  // the arm's present states; empty: none
  bool fewest_switches = false;
};

// The arm over the map. The base pose comes from the model: one more call, only when a figure
// is wanted.
bool WriteArmFigure(densik::Client& client, const GlobalOptions& g, const SolveArgs& a,
                    const densik::OccupancyGrid* grid, const densik::Pose2& target,
                    const densik::SolveResult& result) {
  densik::Pose2 base;
  const densik::ManipulatorResult model = client.GetManipulator(a.manipulator, DeadlineOf(g));
  if (model.ok()) {
    base = densik::wire::FromWire(model.manipulator.base());
  }
  if (!a.base.empty()) base = densik::Pose2(a.base[0], a.base[1], a.base[2]);
  const densik::Solution& s = result.solution;
  const densik::viz::ArmFigure figure{
      grid,
      base,
      {{s.frames, target, s.collision_free ? "#1f77b4" : "#d62728"}},
      std::string(densik::OutcomeName(result.outcome)) + ", error " + std::to_string(s.error)};
  std::ofstream out(a.svg_file);
  out << densik::viz::ArmFigureSvg(figure);
  if (!out) std::cerr << "densik-cli: cannot write " << a.svg_file << "\n";
  return static_cast<bool>(out);
}

int RunSolve(const GlobalOptions& g, const SolveArgs& a) {
  std::optional<densik::OccupancyGrid> grid;
  try {
    if (!a.map_file.empty()) {
      grid = densik::io::LoadMapServerMap(a.map_file, {.unknown_free = a.unknown_free});
    }
    if (a.circles >= 0) grid = densik::tools::CircleFieldGrid(a.circles, a.seed);
  } catch (const std::exception& e) {
    std::cerr << "densik-cli: " << e.what() << "\n";
    return kLocalError;
  }
  densik::ObstacleMap map;
  if (grid) {
    map = densik::ObstacleMap(
        *grid, a.inline_map ? densik::MapTransfer::kInline : densik::MapTransfer::kById);
  }
  densik::SolveSettings settings;
  settings.manipulator = a.manipulator;
  settings.avoidance = densik::wire::AvoidanceFromName(a.avoidance);
  settings.tolerance = a.tolerance;
  if (!a.base.empty()) settings.base = densik::Pose2(a.base[0], a.base[1], a.base[2]);
  settings.outside_occupied = a.outside_occupied;
  settings.preset = densik::wire::SearchPresetFromName(a.preset);
  settings.search_mode = densik::wire::SearchModeFromName(a.mode);
  settings.beam_width = a.beam_width;
  settings.node_budget = a.node_budget;
  settings.time_budget_ms = a.time_budget_ms;
  settings.current_states = a.current;
  if (a.fewest_switches) settings.objective = densik::v1::OBJECTIVE_FEWEST_SWITCHES;
  const densik::Pose2 target(a.x, a.y, a.theta);

  densik::Client client(g.server, ClientOptionsOf(g));
  const auto start = std::chrono::steady_clock::now();
  const densik::SolveResult result = client.Solve(target, map, settings, DeadlineOf(g));
  const double round_trip_us =
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
  if (!result.ok()) return Fail(g, "Solve", result.status);
  const densik::Solution& s = result.solution;
  const double solve_us = std::chrono::duration<double, std::micro>(s.solve_time).count();

  if (!a.svg_file.empty() &&
      !WriteArmFigure(client, g, a, grid ? &*grid : nullptr, target, result)) {
    return kLocalError;
  }

  if (g.json) {
    json frames = json::array();
    for (const densik::Pose2& f : s.frames) frames.push_back(PoseJson(f));
    json out = {{"status", "OK"},
                {"target", PoseJson(target)},
                {"outcome", densik::OutcomeName(result.outcome)},
                {"verdict", densik::wire::VerdictName(result.verdict)},
                {"search_nodes", result.search_nodes},
                {"converged", s.converged},
                {"collision_free", s.collision_free},
                {"first_colliding_module", s.first_colliding_module},
                {"error", s.error},
                {"tolerance", a.tolerance ? json(*a.tolerance) : json(nullptr)},
                {"end_effector", PoseJson(s.end_effector)},
                {"states", s.states},
                {"frames", frames},
                {"solve_time_us", solve_us},
                {"round_trip_us", round_trip_us},
                {"map_uploaded", result.map_uploaded}};
    if (result.switches) {
      out["switches"] = *result.switches;
      out["switches_minimal"] = result.switches_minimal;
    }
    if (!map.free_space()) out["map_id"] = map.id();
    if (!a.svg_file.empty()) out["svg"] = a.svg_file;
    std::cout << out.dump(2) << "\n";
    return kOk;
  }
  std::cout << "target      " << PoseText(target) << "\n";
  char tolerance[64] = "the arm's default tolerance";
  if (a.tolerance) std::snprintf(tolerance, sizeof(tolerance), "tolerance %g", *a.tolerance);
  std::printf("outcome     %s (error %.4f, %s, %s)\n", densik::OutcomeName(result.outcome), s.error,
              tolerance,
              s.collision_free
                  ? "collision-free"
                  : ("module " + std::to_string(s.first_colliding_module) + " collides").c_str());
  std::printf("verdict     %s (%lld partial chains searched after the greedy pass)\n",
              densik::wire::VerdictName(result.verdict),
              static_cast<long long>(result.search_nodes));
  std::cout << "end pose    " << PoseText(s.end_effector) << "\n";
  std::cout << "states     ";
  for (int state : s.states) std::cout << " " << state;
  std::cout << "\n";
  if (result.switches) {
    std::printf("switches    %d from --current%s\n", *result.switches,
                result.switches_minimal ? " (proved fewest)" : "");
  }
  std::printf("time        %.1f us solving on the server, %.0f us round trip\n", solve_us,
              round_trip_us);
  if (!map.free_space()) {
    std::cout << "map         " << map.id() << (result.map_uploaded ? " (uploaded)" : "") << "\n";
  }
  if (!a.svg_file.empty()) std::cout << "figure      " << a.svg_file << "\n";
  return kOk;
}

int RunInfo(const GlobalOptions& g, const std::string& name) {
  densik::Client client(g.server, ClientOptionsOf(g));
  std::vector<densik::v1::Manipulator> manipulators;
  if (name.empty()) {
    densik::ManipulatorListResult list = client.ListManipulators(DeadlineOf(g));
    if (!list.ok()) return Fail(g, "ListManipulators", list.status);
    manipulators = std::move(list.manipulators);
  } else {
    densik::ManipulatorResult one = client.GetManipulator(name, DeadlineOf(g));
    if (!one.ok()) return Fail(g, "GetManipulator", one.status);
    manipulators.push_back(std::move(one.manipulator));
  }
  if (g.json) {
    json out = json::array();
    for (const auto& m : manipulators) {
      json modules = json::array();
      for (const auto& module : m.modules()) {
        json states = json::array();
        for (const auto& st : module.states()) {
          states.push_back({{"x", st.transform().x()},
                            {"y", st.transform().y()},
                            {"theta", st.transform().theta()}});
        }
        modules.push_back({{"kind", module.kind()}, {"states", states}});
      }
      out.push_back(
          {{"name", m.name()},
           {"default", m.is_default()},
           {"modules", modules},
           {"reach", m.reach()},
           {"base", {{"x", m.base().x()}, {"y", m.base().y()}, {"theta", m.base().theta()}}},
           {"cell_size", m.density_grid().cell_size()},
           {"orientation_bins", m.density_grid().orientation_bins()},
           {"density_bytes", m.density_bytes()},
           {"length_unit", m.length_unit()},
           {"default_tolerance", m.default_tolerance()},
           {"sector_arms", {{"b", m.sector_arms().b_arm()}, {"c", m.sector_arms().c_arm()}}},
           {"length_scale_squared", m.length_scale_squared()}});
    }
    std::cout << json{{"server", g.server}, {"manipulators", out}}.dump(2) << "\n";
    return kOk;
  }
  for (const auto& m : manipulators) {
    std::printf("%s%s: %d modules, reach %.3f, base (%.3f, %.3f, %.3f)\n", m.name().c_str(),
                m.is_default() ? " (default)" : "", m.modules_size(), m.reach(), m.base().x(),
                m.base().y(), m.base().theta());
    if (m.modules_size() > 0) {
      std::printf("  module 0: %s, %d states\n", m.modules(0).kind().c_str(),
                  m.modules(0).states_size());
    }
    std::printf("  length unit: %s\n",
                m.length_unit().empty() ? "(unit modules)" : m.length_unit().c_str());
    std::printf("  density grid: cell %g, %d orientation bins, %.1f MiB resident\n",
                m.density_grid().cell_size(), m.density_grid().orientation_bins(),
                static_cast<double>(m.density_bytes()) / (1 << 20));
    std::printf("  default tolerance %g; sector arms B %g, C %g; L^2 %g\n", m.default_tolerance(),
                m.sector_arms().b_arm(), m.sector_arms().c_arm(), m.length_scale_squared());
  }
  return kOk;
}

int RunHealth(const GlobalOptions& g) {
  densik::Client client(g.server, ClientOptionsOf(g));
  const densik::HealthResult health =
      client.Health(densik::kInverseKinematicsService, DeadlineOf(g));
  if (!health.ok()) return Fail(g, "Health", health.status);
  if (g.json) {
    std::cout
        << json{{"server", g.server}, {"status", health.state}, {"serving", health.serving}}.dump(2)
        << "\n";
  } else {
    std::cout << g.server << ": " << health.state << "\n";
  }
  return health.serving ? kOk : kUnavailable;
}

int RunPutMap(const GlobalOptions& g, const std::string& file, bool allow_mismatch,
              bool unknown_free) {
  std::optional<densik::ObstacleMap> map;
  try {
    map.emplace(densik::io::LoadMapServerMap(file, {.unknown_free = unknown_free}));
  } catch (const std::exception& e) {
    std::cerr << "densik-cli: " << e.what() << "\n";
    return kLocalError;
  }
  densik::Client client(g.server, ClientOptionsOf(g));
  const densik::PutMapResult put = client.PutObstacleMap(*map, DeadlineOf(g));
  if (!put.ok()) return Fail(g, "PutObstacleMap", put.status);
  const bool digest_matches = put.map_id == map->id();
  if (g.json) {
    std::cout << json{{"map_id", put.map_id},
                      {"local_digest", map->id()},
                      {"digest_matches", digest_matches},
                      {"already_present", put.already_present},
                      {"bytes", put.bytes}}
                     .dump(2)
              << "\n";
  } else {
    std::cout << "map_id " << put.map_id << (put.already_present ? " (already present)" : "")
              << ", " << put.bytes << " bytes\n";
  }
  if (!digest_matches && !allow_mismatch) {
    std::cerr << "densik-cli: the server's map_id differs from the local digest " << map->id()
              << ": client and server disagree on the canonical grid encoding\n";
    return kServerError;
  }
  return kOk;
}

// Every flag of every subcommand.
struct CliOptions {
  GlobalOptions global;
  SolveArgs solve;
  std::string info_name;
  std::string put_file;
  bool allow_mismatch = false;
  bool put_unknown_free = false;
};

void AddSolveFlags(CLI::App* solve_cmd, SolveArgs& solve) {
  solve_cmd->add_option("--x", solve.x, "target x (length units)")->required();
  solve_cmd->add_option("--y", solve.y, "target y (length units)")->required();
  solve_cmd->add_option("--theta", solve.theta, "target orientation (radians)")->required();
  CLI::Option* map_opt =
      solve_cmd->add_option("--map", solve.map_file, "obstacles: a map_server YAML file")
          ->check(CLI::ExistingFile);
  CLI::Option* circles_opt =
      solve_cmd
          ->add_option("--circles", solve.circles,
                       "obstacles: a random field of N circles (radius 0.3-1.0) as in the paper")
          ->check(CLI::NonNegativeNumber);
  map_opt->excludes(circles_opt);
  solve_cmd->add_option("--seed", solve.seed, "seed of the circle field")
      ->capture_default_str()
      ->needs(circles_opt);
  solve_cmd->add_flag("--inline", solve.inline_map,
                      "send the grid with the request instead of by map_id");
  solve_cmd->add_option("--avoidance", solve.avoidance, "NONE, A, AB or ABC")
      ->capture_default_str()
      ->check(CLI::IsMember(densik::wire::AvoidanceNames()));
  solve_cmd
      ->add_option("--tolerance", solve.tolerance,
                   "convergence tolerance (eq. 15; default: the manipulator's)")
      ->check(CLI::NonNegativeNumber);
  solve_cmd
      ->add_option("--base", solve.base,
                   "the arm's base x,y,theta in the map frame (default: the manipulator's)")
      ->delimiter(',')
      ->expected(3);
  solve_cmd->add_option("--manipulator", solve.manipulator, "manipulator name (default: server's)");
  solve_cmd->add_flag("--unknown-free", solve.unknown_free, kUnknownFreeHelp);
  solve_cmd->add_flag("--outside-occupied", solve.outside_occupied,
                      "space outside the grid counts as occupied");
  solve_cmd->add_option("--svg", solve.svg_file, "write a drawing of the arm over the map");
  solve_cmd
      ->add_option("--preset", solve.preset,
                   "search preset: fast, balanced or exact (default: the server's)")
      ->check(CLI::IsMember(densik::wire::SearchPresetNames()));
  solve_cmd
      ->add_option("--mode", solve.mode,
                   "search mode: greedy, depth-first or beam (default: "
                   "the preset's)")
      ->check(CLI::IsMember(densik::wire::SearchModeNames()));
  solve_cmd->add_option("--beam-width", solve.beam_width, "beam mode: chains kept per module")
      ->check(CLI::PositiveNumber);
  solve_cmd
      ->add_option("--node-budget", solve.node_budget,
                   "depth-first: most expansions (0: none but time)")
      ->check(CLI::NonNegativeNumber);
  solve_cmd
      ->add_option("--time-budget-ms", solve.time_budget_ms,
                   "search time budget (default: the server's)")
      ->check(CLI::PositiveNumber);
  solve_cmd
      ->add_option("--current", solve.current,
                   "the arm's present states, one per module, base first (e.g. 2,2,1,...): the "
                   "answer counts its switches from them")
      ->delimiter(',');
  solve_cmd->add_flag("--fewest-switches", solve.fewest_switches,
                      "the converged answer that changes the fewest modules from --current");
}

// The subcommands, in `commands` in the order solve, info, health, put-map.
void AddFlags(CLI::App& app, CliOptions& o, std::vector<CLI::App*>& commands) {
  GlobalOptions& g = o.global;
  app.add_option("--server", g.server, "gRPC target: HOST:PORT, dns:///host:port, ipv4:A,B")
      ->capture_default_str();
  app.add_option("--timeout", g.timeout_s, "deadline of each call, in seconds")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_flag("--json", g.json, "print JSON instead of text");
  densik::tools::AddTlsFlags(app, g.tls);
  app.require_subcommand(1);

  commands.push_back(app.add_subcommand("solve", "inverse kinematics for one target pose"));
  AddSolveFlags(commands.back(), o.solve);
  commands.push_back(app.add_subcommand("info", "the manipulators the server holds"));
  commands.back()->add_option("--manipulator", o.info_name, "only this one");
  commands.push_back(
      app.add_subcommand("health", "grpc.health.v1 status (exit 0 only when SERVING)"));
  CLI::App* put_cmd = app.add_subcommand("put-map", "register a map_server map, print its id");
  commands.push_back(put_cmd);
  put_cmd->add_option("file", o.put_file, "map_server YAML file")
      ->required()
      ->check(CLI::ExistingFile);
  put_cmd->add_flag("--allow-digest-mismatch", o.allow_mismatch,
                    "do not fail when the server's id differs from the local digest");
  put_cmd->add_flag("--unknown-free", o.put_unknown_free, kUnknownFreeHelp);
}

int Run(const CliOptions& o, const std::vector<CLI::App*>& commands) {
  try {
    if (*commands[0]) return RunSolve(o.global, o.solve);
    if (*commands[1]) return RunInfo(o.global, o.info_name);
    if (*commands[2]) return RunHealth(o.global);
    if (*commands[3]) return RunPutMap(o.global, o.put_file, o.allow_mismatch, o.put_unknown_free);
  } catch (const std::exception& e) {
    std::cerr << "densik-cli: " << e.what() << "\n";
    return kLocalError;
  }
  return kUsage;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"densik-cli: calls densik-server"};
  CliOptions options;
  std::vector<CLI::App*> commands;
  AddFlags(app, options, commands);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kOk : kUsage;
  }
  return Run(options, commands);
}
