// densik-bench-client: the paper's experiment through a densik-server.
// Uploads every map with PutObstacleMap, sends every (map, target) pair through Solve by
// map_id, one call at a time, and prints convergence at several tolerances, the server's solve
// time and the round-trip latency per variant. With --verify, every answer is compared with
// the core solver in-process and any difference is an error.
#include <grpcpp/grpcpp.h>
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "densik/client.h"
#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.grpc.pb.h"
#include "densik/wire/option_names.h"
#include "densik/wire/response.h"
#include "densik/wire/solve_request.h"
#include "stats.h"
#include "tls_flags.h"

namespace {

namespace v1 = densik::v1;
using Clock = std::chrono::steady_clock;

constexpr double kTolerances[] = {0.1, 0.2, 0.3, 0.5};
constexpr const char* kToleranceNames[] = {"0.1", "0.2", "0.3", "0.5"};

struct Variant {
  std::string name;
  densik::Avoidance core;
  bool uses_obstacles;  // NONE is the paper's obstacle-free row, as in densik-sim
};

// The p-th percentile by nearest rank, as densik-loadtest reports latencies.
double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return densik::loadtest::Percentile(v, p);
}

bool SameAsCore(const v1::SolveResponse& r, const densik::Solution& s) {
  densik::Solution got;
  densik::wire::FromResponse(r, &got);
  auto same_pose = [](const densik::Pose2& a, const densik::Pose2& b) {
    return a.x() == b.x() && a.y() == b.y() && a.theta() == b.theta();
  };
  return got.states == s.states && got.frames.size() == s.frames.size() &&
         std::equal(got.frames.begin(), got.frames.end(), s.frames.begin(), same_pose) &&
         got.error == s.error && got.collision_free == s.collision_free &&
         got.converged == s.converged && same_pose(got.end_effector, s.end_effector);
}

std::unique_ptr<grpc::ClientContext> Context(double seconds) {
  auto context = std::make_unique<grpc::ClientContext>();
  context->set_deadline(std::chrono::system_clock::now() +
                        std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000)));
  return context;
}

}  // namespace

int main(int argc, char** argv) {
  std::string server = "127.0.0.1:50051";
  std::vector<std::string> map_files;
  std::string targets_file;
  std::vector<std::string> variant_names = {"NONE", "A", "AB", "ABC"};
  std::string json_file;
  bool verify = false;
  int limit = 0;
  CLI::App app{"densik-bench-client: the paper's experiment through densik-server"};
  app.add_option("--server", server, "HOST:PORT")->capture_default_str();
  app.add_option("--maps", map_files, "map_server YAML files")->required();
  app.add_option("--targets", targets_file, "targets CSV (x,y,theta)")->required();
  app.add_option("--variants", variant_names, "NONE,A,AB,ABC")
      ->delimiter(',')
      ->check(CLI::IsMember(densik::wire::AvoidanceNames()))
      ->capture_default_str();
  app.add_option("--limit", limit, "at most this many targets per map (0: all)");
  app.add_flag("--verify", verify,
               "compare every answer with the core solver in-process (paper-17)");
  app.add_option("--json", json_file, "write the figures as JSON");
  densik::tools::TlsFlags tls_flags;
  densik::tools::AddTlsFlags(app, tls_flags);
  CLI11_PARSE(app, argc, argv);

  std::vector<Variant> variants;
  for (const std::string& name : variant_names) {
    const densik::Avoidance avoidance = densik::wire::AvoidanceFromName(name);
    variants.push_back({name, avoidance, avoidance != densik::Avoidance::kNone});
  }

  std::vector<densik::OccupancyGrid> maps;
  std::vector<std::vector<densik::Pose2>> targets_per_map;
  densik::TlsOptions tls;
  try {
    tls = tls_flags.Load();
    const std::vector<densik::Pose2> targets = densik::LoadTargetsCsv(targets_file);
    for (const std::string& file : map_files) {
      maps.push_back(densik::io::LoadMapServerMap(file));
      std::vector<densik::Pose2> free_targets;  // targets in an occupied cell are skipped
      for (const densik::Pose2& t : targets) {
        if (limit > 0 && static_cast<int>(free_targets.size()) >= limit) break;
        if (!maps.back().OccupiedAt(t.translation())) free_targets.push_back(t);
      }
      targets_per_map.push_back(std::move(free_targets));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "densik-bench-client: %s\n", e.what());
    return 1;
  }

  grpc::ChannelArguments args;
  args.SetMaxSendMessageSize(64 << 20);
  auto stub = v1::InverseKinematics::NewStub(densik::CreateChannel(server, tls, args));
  std::vector<densik::wire::ObstacleMap> obstacle_maps;
  for (size_t m = 0; m < maps.size(); ++m) {
    obstacle_maps.emplace_back(maps[m]);
    v1::PutObstacleMapRequest put;
    *put.mutable_grid() = obstacle_maps.back().grid();
    v1::PutObstacleMapResponse id;
    const grpc::Status s = stub->PutObstacleMap(Context(30).get(), put, &id);
    if (!s.ok()) {
      std::fprintf(stderr, "densik-bench-client: PutObstacleMap %s: %s\n", map_files[m].c_str(),
                   s.error_message().c_str());
      return 1;
    }
    if (id.map_id() != obstacle_maps.back().id()) {
      std::fprintf(stderr, "densik-bench-client: the server's map_id for %s is not the client's\n",
                   map_files[m].c_str());
      return 1;
    }
  }

  // The in-process reference, only with --verify.
  std::optional<densik::Manipulator> arm;
  std::optional<densik::SectionDensities> densities;
  std::optional<densik::Solver> solver;
  std::vector<densik::ObstacleField> fields;
  if (verify) {
    arm.emplace(densik::MakePaperManipulator(17));
    densities.emplace(densik::SectionDensities::Build(*arm));
    solver.emplace(*arm, *densities);
    for (const densik::OccupancyGrid& g : maps) fields.emplace_back(*arm, g);
  }

  nlohmann::json json;
  std::printf("%-6s %6s %8s %8s %8s %8s %8s %7s %9s %9s %9s %9s %9s\n", "variant", "n", "conv0.1",
              "conv0.2", "conv0.3", "conv0.5", "err_all", "free%", "solve_us", "rtt_p50", "rtt_p90",
              "rtt_p99", "rtt_mean");
  int64_t failures = 0, mismatches = 0, verified = 0;
  for (const Variant& variant : variants) {
    std::vector<double> rtt_us, solve_us;
    int converged[4] = {0, 0, 0, 0};
    int free = 0;
    double err_sum = 0.0;
    densik::wire::SolveSettings settings;
    settings.avoidance = variant.core;
    // The paper's pass, whatever the server's default preset: the in-process comparison
    // (--verify) runs the core Solver.
    settings.preset = densik::v1::SEARCH_PRESET_FAST;
    for (size_t m = 0; m < maps.size(); ++m) {
      for (const densik::Pose2& target : targets_per_map[m]) {
        const v1::SolveRequest request = densik::wire::MakeSolveRequest(
            target, variant.uses_obstacles ? obstacle_maps[m] : densik::wire::ObstacleMap(),
            settings);
        v1::SolveResponse response;
        const Clock::time_point start = Clock::now();
        const grpc::Status s = stub->Solve(Context(10).get(), request, &response);
        rtt_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - start).count());
        if (!s.ok()) {
          if (failures++ < 5) {
            std::fprintf(stderr, "Solve failed: %s\n", s.error_message().c_str());
          }
          continue;
        }
        solve_us.push_back(response.solve_time_us());
        err_sum += response.error();
        free += response.collision_free();
        for (int t = 0; t < 4; ++t) {
          converged[t] += response.collision_free() && response.error() <= kTolerances[t];
        }
        if (verify) {
          densik::SolveOptions options;
          options.avoidance = variant.core;
          const densik::Solution expected =
              solver->Solve(target, variant.uses_obstacles ? &fields[m] : nullptr, options);
          ++verified;
          mismatches += !SameAsCore(response, expected);
        }
      }
    }
    const double n = static_cast<double>(solve_us.size());
    nlohmann::json v;
    for (int t = 0; t < 4; ++t)
      v["conv"][kToleranceNames[t]] = n > 0 ? 100.0 * converged[t] / n : 0;
    v["err_all"] = n > 0 ? err_sum / n : 0;
    v["free_pct"] = n > 0 ? 100.0 * free / n : 0;
    v["n"] = solve_us.size();
    v["solve_med_us"] = Percentile(solve_us, 50);
    v["rtt_us"] = {{"p50", Percentile(rtt_us, 50)},
                   {"p90", Percentile(rtt_us, 90)},
                   {"p99", Percentile(rtt_us, 99)},
                   {"mean", rtt_us.empty() ? 0.0 : [&] {
                      double sum = 0;
                      for (double x : rtt_us) sum += x;
                      return sum / static_cast<double>(rtt_us.size());
                    }()}};
    json["variants"][variant.name] = v;
    std::printf(
        "%-6s %6d %7.1f%% %7.1f%% %7.1f%% %7.1f%% %8.3f %6.1f%% %9.1f %9.1f %9.1f %9.1f %9.1f\n",
        variant.name.c_str(), static_cast<int>(n), v["conv"]["0.1"].get<double>(),
        v["conv"]["0.2"].get<double>(), v["conv"]["0.3"].get<double>(),
        v["conv"]["0.5"].get<double>(), v["err_all"].get<double>(), v["free_pct"].get<double>(),
        v["solve_med_us"].get<double>(), v["rtt_us"]["p50"].get<double>(),
        v["rtt_us"]["p90"].get<double>(), v["rtt_us"]["p99"].get<double>(),
        v["rtt_us"]["mean"].get<double>());
  }
  json["server"] = server;
  json["failures"] = failures;
  if (verify) {
    json["verified"] = verified;
    json["mismatches"] = mismatches;
    std::printf("\nverify: %lld answers compared with the core solver in-process, %lld differ\n",
                static_cast<long long>(verified), static_cast<long long>(mismatches));
  }
  if (!json_file.empty()) {
    std::ofstream out(json_file);
    out << json.dump(2) << "\n";
  }
  if (failures > 0)
    std::fprintf(stderr, "densik-bench-client: %lld calls failed\n",
                 static_cast<long long>(failures));
  return failures == 0 && mismatches == 0 ? 0 : 1;
}
