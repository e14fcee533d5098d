// Google Benchmark of a Solve's way over the wire, without the transport. Answers: the server
// fills a SolveResponse from a solution (wire/response.h), serializes it, the client parses it
// into an arena message and converts it back (densik::ToSolveResult); once per answer and for
// a SolveBatch of 1000. Solutions: the greedy ABC pass on the paper benchmark's map_1000.
// Requests: the server parses a request by map_id and validates it into a query
// (ToSolveQuery, ToBatchQuery); once per Solve and for a SolveBatch of 1000.
// Data: tests/data/bench (DENSIK_BENCH_DATA_DIR).
#include <benchmark/benchmark.h>
#include <google/protobuf/arena.h>

#include <string>
#include <vector>

#include "densik/client.h"
#include "densik/density.h"
#include "densik/io/map_file.h"
#include "densik/manipulator.h"
#include "densik/map_io.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"

namespace {

struct Answers {
  std::vector<densik::Solution> solutions;
  std::vector<densik::Pose2> targets;  // the 1000 solved, in order
  Answers() {
    const densik::Manipulator manipulator = densik::MakePaperManipulator(17);
    const densik::SectionDensities densities = densik::SectionDensities::Build(manipulator);
    const densik::Solver solver(manipulator, densities);
    const densik::ObstacleField field(
        manipulator,
        densik::io::LoadMapServerMap(std::string(DENSIK_BENCH_DATA_DIR) + "/map_1000.yaml"));
    const std::vector<densik::Pose2> targets =
        densik::LoadTargetsCsv(std::string(DENSIK_BENCH_DATA_DIR) + "/targets.csv");
    for (size_t k = 0; k < 1000; ++k) {
      this->targets.push_back(targets[k * targets.size() / 1000]);
      solutions.push_back(solver.Solve(this->targets.back(), &field, {}));
    }
  }
};

const Answers& Shared() {
  static const Answers answers;
  return answers;
}

// One answer: server-side fill and serialize, client-side parse and convert.
void BM_SolveAnswerRoundTrip(benchmark::State& state) {
  const Answers& a = Shared();
  std::string wire;
  size_t i = 0;
  for (auto _ : state) {
    const densik::Solution& s = a.solutions[i];
    i = (i + 1) % a.solutions.size();
    {
      google::protobuf::Arena arena;
      auto* response = google::protobuf::Arena::CreateMessage<densik::v1::SolveResponse>(&arena);
      densik::wire::FromSolution(s, densik::v1::OUTCOME_CONVERGED, response);
      wire.clear();
      response->SerializeToString(&wire);
    }
    google::protobuf::Arena arena;
    auto* parsed = google::protobuf::Arena::CreateMessage<densik::v1::SolveResponse>(&arena);
    if (!parsed->ParseFromString(wire)) state.SkipWithError("parse failed");
    benchmark::DoNotOptimize(densik::ToSolveResult(grpc::Status::OK, *parsed));
  }
  state.counters["bytes"] = static_cast<double>(wire.size());
}
BENCHMARK(BM_SolveAnswerRoundTrip)->Unit(benchmark::kMicrosecond);

// The answers of a SolveBatch of 1000 targets: fill and serialize, parse (no conversion).
void BM_BatchAnswerRoundTrip(benchmark::State& state) {
  const Answers& a = Shared();
  std::string wire;
  for (auto _ : state) {
    {
      google::protobuf::Arena arena;
      auto* response =
          google::protobuf::Arena::CreateMessage<densik::v1::SolveBatchResponse>(&arena);
      for (const densik::Solution& s : a.solutions) {
        densik::wire::FromSolution(s, densik::v1::OUTCOME_CONVERGED, response->add_results());
      }
      wire.clear();
      response->SerializeToString(&wire);
    }
    google::protobuf::Arena arena;
    auto* parsed = google::protobuf::Arena::CreateMessage<densik::v1::SolveBatchResponse>(&arena);
    if (!parsed->ParseFromString(wire)) state.SkipWithError("parse failed");
    benchmark::DoNotOptimize(parsed->results_size());
  }
  state.counters["bytes"] = static_cast<double>(wire.size());
}
BENCHMARK(BM_BatchAnswerRoundTrip)->Unit(benchmark::kMicrosecond);

// A map_id request as the client library sends it: map_1000 by id, ABC, the fast preset.
densik::ObstacleMap ById() {
  return densik::ObstacleMap(
      densik::io::LoadMapServerMap(std::string(DENSIK_BENCH_DATA_DIR) + "/map_1000.yaml"));
}
densik::SolveSettings Fast() {
  densik::SolveSettings settings;
  settings.preset = densik::v1::SEARCH_PRESET_FAST;
  return settings;
}

// One Solve request: server-side parse and validation.
void BM_SolveRequestToQuery(benchmark::State& state) {
  const Answers& a = Shared();
  const densik::ObstacleMap map = ById();
  std::vector<std::string> wires;
  for (const densik::Pose2& t : a.targets) {
    wires.push_back(densik::MakeSolveRequest(t, map, Fast()).SerializeAsString());
  }
  const densik::wire::RequestLimits limits;
  size_t i = 0;
  for (auto _ : state) {
    google::protobuf::Arena arena;
    auto* request = google::protobuf::Arena::CreateMessage<densik::v1::SolveRequest>(&arena);
    if (!request->ParseFromString(wires[i])) state.SkipWithError("parse failed");
    i = (i + 1) % wires.size();
    densik::wire::SolveQuery query;
    if (!densik::wire::ToSolveQuery(*request, limits, &query).ok()) {
      state.SkipWithError("rejected");
    }
    benchmark::DoNotOptimize(query);
  }
}
BENCHMARK(BM_SolveRequestToQuery)->Unit(benchmark::kMicrosecond);

// A SolveBatch request of 1000 targets: server-side parse and validation.
void BM_BatchRequestToQuery(benchmark::State& state) {
  const Answers& a = Shared();
  const std::string wire =
      densik::MakeSolveBatchRequest(a.targets, ById(), Fast()).SerializeAsString();
  const densik::wire::RequestLimits limits;
  for (auto _ : state) {
    google::protobuf::Arena arena;
    auto* request = google::protobuf::Arena::CreateMessage<densik::v1::SolveBatchRequest>(&arena);
    if (!request->ParseFromString(wire)) state.SkipWithError("parse failed");
    densik::wire::BatchQuery query;
    if (!densik::wire::ToBatchQuery(*request, limits, &query).ok()) {
      state.SkipWithError("rejected");
    }
    benchmark::DoNotOptimize(query);
  }
  state.counters["bytes"] = static_cast<double>(wire.size());
}
BENCHMARK(BM_BatchRequestToQuery)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
