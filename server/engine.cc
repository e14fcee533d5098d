#include "engine.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "densik/fewest_switches.h"
#include "densik/path_search.h"
#include "densik/wire/digest.h"
#include "densik/wire/enums.h"
#include "densik/wire/error_reason.h"
#include "densik/wire/manipulator.h"
#include "densik/wire/request_validation.h"
#include "densik/wire/response.h"
#include "transition_plans.h"

namespace densik::server {

void Catalog::Add(std::unique_ptr<LoadedManipulator> manipulator) {
  manipulators_.push_back(std::move(manipulator));
}

const LoadedManipulator* Catalog::Find(std::string_view name) const {
  if (manipulators_.empty()) return nullptr;
  if (name.empty()) return manipulators_.front().get();
  for (const auto& m : manipulators_) {
    if (m->manipulator.name() == name) return m.get();
  }
  return nullptr;
}

size_t Catalog::density_bytes() const {
  size_t bytes = 0;
  for (const auto& m : manipulators_) bytes += m->densities.memory_bytes();
  return bytes;
}

void LoadedManipulator::AttachReachTable(ReachTable table) {
  if (table_searcher_owned_) throw std::logic_error("reach table already attached");
  reach_ = std::make_unique<const ReachTable>(std::move(table));
  table_searcher_owned_ = std::make_unique<const Searcher>(manipulator, densities, reach_.get());
  table_searcher_.store(table_searcher_owned_.get(), std::memory_order_release);
}

Engine::Engine(const RequestLimits& limits, size_t map_cache_bytes, int threads,
               prometheus::Registry& metrics, std::unique_ptr<MapStore> map_store)
    : limits_(limits), maps_(map_cache_bytes), map_store_(std::move(map_store)), pool_(threads) {
  maps_loaded_from_disk_ = &prometheus::BuildCounter()
                                .Name("densik_maps_loaded_from_disk_total")
                                .Help("Registered maps read back from the map store (--cache-dir)")
                                .Register(metrics)
                                .Add({});
  map_store_write_errors_ = &prometheus::BuildCounter()
                                 .Name("densik_map_store_write_errors_total")
                                 .Help("Registered maps the map store could not write")
                                 .Register(metrics)
                                 .Add({});
  auto& solves = prometheus::BuildCounter()
                     .Name("densik_solves_total")
                     .Help("Solves by outcome")
                     .Register(metrics);
  for (v1::Outcome o : {v1::OUTCOME_CONVERGED, v1::OUTCOME_NOT_CONVERGED, v1::OUTCOME_COLLISION,
                        v1::OUTCOME_UNREACHABLE}) {
    std::string name = wire::OutcomeName(o);
    std::transform(name.begin(), name.end(), name.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    outcome_counters_[o] = &solves.Add({{"outcome", name}});
  }
}

Engine::~Engine() { pool_.Stop(); }

void Engine::Publish(std::unique_ptr<const Catalog> catalog) {
  if (owned_catalog_) throw std::logic_error("engine: catalog already published");
  owned_catalog_ = std::move(catalog);
  catalog_.store(owned_catalog_.get(), std::memory_order_release);
}

namespace {

// The manipulator's own settings where the request leaves them to the server: its tolerance
// (unless the request set one) and its L^2.
void ApplyArmSettings(const ArmSettings& settings, bool tolerance_set, SolveOptions* options) {
  if (!tolerance_set) options->tolerance = settings.tolerance;
  options->length_scale_squared = settings.length_scale_squared;
}

grpc::Status NotServing() {
  return wire::MakeError(grpc::StatusCode::UNAVAILABLE, wire::ErrorReason::kNotServing,
                         "densities are not resident yet; retry when health is SERVING");
}

}  // namespace

grpc::Status Engine::Lookup(const std::string& name, const LoadedManipulator** out) const {
  const Catalog* c = catalog();
  if (c == nullptr) return NotServing();
  *out = c->Find(name);
  if (*out == nullptr) {
    std::string names;
    for (const auto& m : c->manipulators())
      names += (names.empty() ? "" : ", ") + m->manipulator.name();
    return wire::MakeError(
        grpc::StatusCode::NOT_FOUND, wire::ErrorReason::kManipulatorNotFound,
        fmt::format("manipulator: no manipulator named '{}' (this server holds: {})", name, names),
        {{"manipulator", name}});
  }
  return grpc::Status::OK;
}

grpc::Status Engine::ResolveObstacles(ObstacleSpec& spec, const LoadedManipulator& manipulator,
                                      bool outside_occupied,
                                      std::shared_ptr<const ObstacleField>* out) {
  switch (spec.kind) {
    case ObstacleSpec::Kind::kFreeSpace:
      out->reset();
      return grpc::Status::OK;
    case ObstacleSpec::Kind::kInlineGrid:
      *out = std::make_shared<const ObstacleField>(manipulator.manipulator, std::move(*spec.grid),
                                                   manipulator.settings.sectors);
      return grpc::Status::OK;
    case ObstacleSpec::Kind::kMapId:
      *out = maps_.Field(spec.map_id, manipulator.manipulator, manipulator.settings.sectors,
                         outside_occupied);
      if (*out == nullptr && LoadStoredMap(spec.map_id)) {
        *out = maps_.Field(spec.map_id, manipulator.manipulator, manipulator.settings.sectors,
                           outside_occupied);
      }
      if (*out == nullptr) {
        const std::string id = wire::ToHex(spec.map_id);
        return wire::MakeError(grpc::StatusCode::NOT_FOUND, wire::ErrorReason::kMapNotFound,
                               fmt::format("map_id: this server holds no map {} (never uploaded "
                                           "or evicted); upload the grid with PutObstacleMap and "
                                           "retry",
                                           id),
                               {{"map_id", id}});
      }
      return grpc::Status::OK;
  }
  return grpc::Status(grpc::StatusCode::INTERNAL, "unknown obstacle kind");
}

bool Engine::LoadStoredMap(const Digest& id) {
  if (map_store_ == nullptr) return false;
  std::lock_guard lock(map_load_mutex_);
  if (maps_.Contains(id)) return true;  // read by the call that held the lock before
  const MapLoadResult loaded = map_store_->Load(id, limits_);
  if (loaded.status == MapFileStatus::kOtherVersion) {
    spdlog::info("map store: {} ignored", loaded.detail);
  }
  if (loaded.status != MapFileStatus::kLoaded) return false;
  if (!maps_.Put(*loaded.grid).stored) return false;
  maps_loaded_from_disk_->Increment();
  spdlog::info("map {} loaded from {}", wire::ToHex(id), loaded.detail);
  return true;
}

template <typename Query>
grpc::Status Engine::Resolve(Query* query, const LoadedManipulator** manipulator,
                             std::shared_ptr<const ObstacleField>* obstacles) {
  if (grpc::Status s = Lookup(query->manipulator, manipulator); !s.ok()) return s;
  ApplyArmSettings((*manipulator)->settings, query->tolerance_set, &query->options.solve);
  if (grpc::Status s = wire::CheckCurrentStates(query->current_states, (*manipulator)->manipulator);
      !s.ok()) {
    return s;
  }
  try {
    return ResolveObstacles(query->obstacles, **manipulator, query->outside_occupied, obstacles);
  } catch (const std::exception& e) {
    // Validation should have caught anything the core rejects; this is a bug if it happens.
    return grpc::Status(grpc::StatusCode::INTERNAL,
                        std::string("obstacle preparation failed: ") + e.what());
  }
}

void Engine::SolveOne(const LoadedManipulator& manipulator, const Pose2& target,
                      const ObstacleField* obstacles, const SearchOptions& options,
                      const PresentConfiguration& present, v1::SolveResponse* response) {
  if (present.plan_transition) {
    SolveWithTransition(manipulator, target, obstacles, options, present, response);
    return;
  }
  SearchResult result;
  bool minimal = false;
  if (present.fewest_switches) {
    SwitchSearchResult fewest =
        SearchFewestSwitches(manipulator.searcher(), target, obstacles, options, present.states);
    result = std::move(fewest.search);
    minimal = fewest.minimal;
  } else {
    result = manipulator.searcher().Search(target, obstacles, options);
  }
  Answer(manipulator, target, options, result, present.states, minimal, response);
}

void Engine::SolveWithTransition(const LoadedManipulator& manipulator, const Pose2& target,
                                 const ObstacleField* obstacles, const SearchOptions& options,
                                 const PresentConfiguration& present, v1::SolveResponse* response) {
  const auto start = std::chrono::steady_clock::now();
  const auto deadline = options.time_budget.count() > 0
                            ? start + options.time_budget
                            : std::chrono::steady_clock::time_point::max();
  const Manipulator& arm = manipulator.manipulator;
  TransitionPlans plans(obstacles, arm, present.states, options.solve.base.value_or(arm.base()),
                        deadline);
  const ConfigurationFilter safe = [&plans](std::span<const int> s) { return plans.Safe(s); };
  SearchResult result;
  bool minimal = false;
  if (!present.fewest_switches) result = manipulator.searcher().Search(target, obstacles, options);
  // The fewest-switches search among the answers with a safe transition: the objective's own,
  // or the fallback when the preset's answer has none.
  if (present.fewest_switches ||
      (result.solution.converged && !plans.Safe(result.solution.states))) {
    SearchOptions left = options;
    if (options.time_budget.count() > 0) {
      left.time_budget = std::max(std::chrono::nanoseconds(1),
                                  options.time_budget - (std::chrono::steady_clock::now() - start));
    }
    SwitchSearchResult fewest =
        SearchFewestSwitches(manipulator.searcher(), target, obstacles, left, present.states, safe);
    if (present.fewest_switches || fewest.accepted) {
      result = std::move(fewest.search);
      minimal = present.fewest_switches && fewest.minimal;
    }
  }
  Answer(manipulator, target, options, result, present.states, minimal, response);
  if (result.solution.converged) wire::SetTransition(plans.To(result.solution.states), response);
}

void Engine::Answer(const LoadedManipulator& manipulator, const Pose2& target,
                    const SearchOptions& options, const SearchResult& result,
                    std::span<const int> present, bool minimal, v1::SolveResponse* response) {
  const v1::Outcome outcome =
      wire::ClassifyOutcome(result, target, manipulator.manipulator, options.solve);
  outcome_counters_[outcome]->Increment();
  wire::FromSearchResult(result, outcome, response);
  wire::SetSwitches(present, result.solution, minimal, response);
}

grpc::Status Engine::Solve(const v1::SolveRequest& request, v1::SolveResponse* response,
                           std::chrono::system_clock::time_point deadline) {
  SolveQuery query;
  if (grpc::Status s = wire::ToSolveQuery(request, limits_, &query); !s.ok()) return s;
  // The search may not outlive the call: its budget ends at the deadline at the latest.
  if (deadline != std::chrono::system_clock::time_point::max()) {
    const auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(
        deadline - std::chrono::system_clock::now());
    query.options.time_budget =
        std::max(std::chrono::nanoseconds(1), std::min(query.options.time_budget, left));
  }
  const LoadedManipulator* manipulator = nullptr;
  std::shared_ptr<const ObstacleField> obstacles;
  if (grpc::Status s = Resolve(&query, &manipulator, &obstacles); !s.ok()) return s;
  try {
    SolveOne(*manipulator, query.target, obstacles.get(), query.options,
             {query.current_states, query.fewest_switches, query.plan_transition}, response);
  } catch (const std::exception& e) {
    // Validation should have caught anything the core rejects; this is a bug if it happens.
    return grpc::Status(grpc::StatusCode::INTERNAL, std::string("solve failed: ") + e.what());
  }
  return grpc::Status::OK;
}

PathOptions Engine::ToPathOptions(const PathQuery& query,
                                  std::chrono::system_clock::time_point deadline) {
  PathOptions options;
  options.search = query.options;
  options.candidates = query.candidates;
  options.plan_transitions = query.plan_transition;
  options.transition.max_motions = TransitionPlans::kPathMaxMotions;
  if (deadline != std::chrono::system_clock::time_point::max()) {
    options.deadline = std::chrono::steady_clock::now() +
                       std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                           deadline - std::chrono::system_clock::now());
  }
  return options;
}

grpc::Status Engine::SolvePath(const v1::SolvePathRequest& request, v1::SolvePathResponse* response,
                               std::chrono::system_clock::time_point deadline) {
  const auto start = std::chrono::steady_clock::now();
  PathQuery query;
  if (grpc::Status s = wire::ToPathQuery(request, limits_, &query); !s.ok()) return s;
  const LoadedManipulator* manipulator = nullptr;
  std::shared_ptr<const ObstacleField> obstacles;
  if (grpc::Status s = Resolve(&query, &manipulator, &obstacles); !s.ok()) return s;
  try {
    const PathResult path = SearchPath(manipulator->searcher(), query.targets, obstacles.get(),
                                       query.current_states, ToPathOptions(query, deadline));
    if (!path.complete) {
      return wire::MakeError(
          grpc::StatusCode::DEADLINE_EXCEEDED, wire::ErrorReason::kDeadlineExceeded,
          fmt::format("path stopped after {} of {} waypoints: the call's deadline passed",
                      path.waypoints.size(), query.targets.size()));
    }
    WritePath(*manipulator, query, path, response);
  } catch (const std::exception& e) {
    return grpc::Status(grpc::StatusCode::INTERNAL, std::string("path failed: ") + e.what());
  }
  response->set_wall_time_us(
      std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count());
  return grpc::Status::OK;
}

void Engine::WritePath(const LoadedManipulator& manipulator, const PathQuery& query,
                       const PathResult& path, v1::SolvePathResponse* response) {
  response->mutable_waypoints()->Reserve(static_cast<int>(path.waypoints.size()));
  for (size_t k = 0; k < path.waypoints.size(); ++k) {
    const PathWaypoint& w = path.waypoints[k];
    v1::SolveResponse* answer = response->add_waypoints();
    Answer(manipulator, query.targets[k], query.options, w.search, w.previous, false, answer);
    if (w.transition) wire::SetTransition(*w.transition, answer);
  }
  response->set_converged_waypoints(path.converged);
  response->set_total_switches(path.total_switches);
}

grpc::Status Engine::PrepareBatch(const v1::SolveBatchRequest& request, BatchJob* job) {
  if (grpc::Status s = wire::ToBatchQuery(request, limits_, &job->query); !s.ok()) return s;
  return Resolve(&job->query, &job->manipulator, &job->obstacles);
}

void Engine::RunBatch(const BatchJob& job, v1::SolveBatchResponse* results,
                      std::chrono::system_clock::time_point deadline,
                      std::function<bool()> cancelled, std::function<void(grpc::Status)> done) {
  const int n = static_cast<int>(job.query.targets.size());
  results->mutable_results()->Reserve(n);
  for (int k = 0; k < n; ++k) results->add_results();

  // Workers take chunks of targets from a shared counter; the last worker to finish answers.
  constexpr int kChunk = 16;
  enum Stop : int { kRunning = 0, kDeadline, kCancelled, kFailed };
  struct State {
    std::atomic<int> next{0};
    std::atomic<int> workers{0};
    std::atomic<int> stop{kRunning};  // the first reason to stop wins
    std::string failure;              // written once, by the worker that sets kFailed
    std::chrono::system_clock::time_point deadline;
    std::function<bool()> cancelled;
    std::function<void(grpc::Status)> done;

    void StopFor(Stop reason) {
      int expected = kRunning;
      stop.compare_exchange_strong(expected, reason);
    }
  };
  auto state = std::make_shared<State>();
  state->deadline = deadline;
  state->cancelled = std::move(cancelled);
  state->done = std::move(done);
  const int workers = std::clamp((n + kChunk - 1) / kChunk, 1, pool_.size());
  state->workers.store(workers);
  for (int w = 0; w < workers; ++w) {
    pool_.Submit([this, &job, results, state, n] {
      try {
        for (int begin = state->next.fetch_add(kChunk); begin < n && state->stop.load() == kRunning;
             begin = state->next.fetch_add(kChunk)) {
          // The deadline first: a call whose deadline passed is also cancelled by gRPC.
          if (std::chrono::system_clock::now() >= state->deadline) {
            state->StopFor(kDeadline);
            break;
          }
          if (state->cancelled()) {
            // gRPC cancels a call when its deadline timer fires, which can be seen here a
            // moment before this thread's clock reaches the deadline: a cancellation within
            // the last 50 ms before the deadline is the deadline's.
            const bool at_deadline =
                std::chrono::system_clock::now() >= state->deadline - std::chrono::milliseconds(50);
            state->StopFor(at_deadline ? kDeadline : kCancelled);
            break;
          }
          for (int k = begin; k < std::min(begin + kChunk, n); ++k) {
            SolveOne(
                *job.manipulator, job.query.targets[static_cast<size_t>(k)], job.obstacles.get(),
                job.query.options,
                {job.query.current_states, job.query.fewest_switches, job.query.plan_transition},
                results->mutable_results(k));
          }
        }
      } catch (const std::exception& e) {
        int expected = kRunning;
        if (state->stop.compare_exchange_strong(expected, kFailed)) state->failure = e.what();
      }
      if (state->workers.fetch_sub(1) == 1) {
        switch (state->stop.load()) {
          case kFailed:
            state->done(
                grpc::Status(grpc::StatusCode::INTERNAL, "solve failed: " + state->failure));
            break;
          case kDeadline:
            state->done(wire::MakeError(grpc::StatusCode::DEADLINE_EXCEEDED,
                                        wire::ErrorReason::kDeadlineExceeded,
                                        "batch stopped: the call's deadline passed"));
            break;
          case kCancelled:
            state->done(grpc::Status(grpc::StatusCode::CANCELLED, "batch cancelled"));
            break;
          default:
            state->done(grpc::Status::OK);
        }
      }
    });
  }
}

grpc::Status Engine::PutObstacleMap(const v1::PutObstacleMapRequest& request,
                                    v1::PutObstacleMapResponse* response) {
  OccupancyGrid grid;
  if (grpc::Status s = wire::ToUploadedGrid(request, limits_, &grid); !s.ok()) return s;
  const MapRegistry::PutResult put = maps_.Put(grid);
  if (!put.stored) {
    return wire::MakeError(grpc::StatusCode::RESOURCE_EXHAUSTED, wire::ErrorReason::kMapCacheFull,
                           fmt::format("grid: {} bytes exceed the map cache of {} bytes "
                                       "(--map-cache-bytes); send it inline instead",
                                       put.bytes, maps_.stats().capacity_bytes));
  }
  if (map_store_ != nullptr) {
    // The map is held in memory either way: a failed write only costs a restarted server
    // this map (its clients upload it again).
    try {
      if (!map_store_->Store(put.id, grid)) {
        spdlog::warn("map {} not written to the map store: larger than its bound",
                     wire::ToHex(put.id));
      }
    } catch (const std::exception& e) {
      map_store_write_errors_->Increment();
      spdlog::warn("map {} not written to the map store: {}", wire::ToHex(put.id), e.what());
    }
  }
  wire::ToPutObstacleMapResponse(put.id, put.already_present, put.bytes, response);
  return grpc::Status::OK;
}

grpc::Status Engine::GetManipulator(const v1::GetManipulatorRequest& request,
                                    v1::Manipulator* response) const {
  const LoadedManipulator* m = nullptr;
  if (grpc::Status s = Lookup(request.name(), &m); !s.ok()) return s;
  wire::FromManipulator(m->manipulator, m->settings, m->length_unit, m->densities,
                        m == catalog()->Find(""), response);
  return grpc::Status::OK;
}

grpc::Status Engine::ListManipulators(v1::ListManipulatorsResponse* response) const {
  const Catalog* c = catalog();
  if (c == nullptr) return NotServing();
  bool first = true;
  for (const auto& m : c->manipulators()) {
    wire::FromManipulator(m->manipulator, m->settings, m->length_unit, m->densities, first,
                          response->add_manipulators());
    first = false;
  }
  return grpc::Status::OK;
}

}  // namespace densik::server
