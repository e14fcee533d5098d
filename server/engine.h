// What the service does, apart from the transport: the manipulators with their densities
// resident, the map registry, and the solves (one, or a batch in parallel). The gRPC service
// class only adapts calls to these functions.
#pragma once

#include <atomic>
#include <chrono>
#include <cstddef>
#include <functional>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <grpcpp/support/status.h>
#include <prometheus/counter.h>
#include <prometheus/registry.h>

#include "densik/arm_model.h"
#include "densik/density.h"
#include "densik/manipulator.h"
#include "densik/path_search.h"
#include "densik/reach.h"
#include "densik/search.h"
#include "densik/sectors.h"
#include "densik/solver.h"
#include "densik/v1/inverse_kinematics.pb.h"
#include "densik/wire/query.h"
#include "densik/wire/request_limits.h"
#include "map_registry.h"
#include "map_store.h"
#include "thread_pool.h"

namespace densik::server {

using wire::BatchQuery;
using wire::ObstacleSpec;
using wire::PathQuery;
using wire::RequestLimits;
using wire::SolveQuery;

/// A manipulator with its settings, section densities, solver and searchers. Not movable: the
/// solver and the searchers refer to the other members.
struct LoadedManipulator {
  /// The densities must be built with arm.settings.density.
  LoadedManipulator(ArmModel arm, SectionDensities d)
      : manipulator(std::move(arm.manipulator)),
        settings(arm.settings),
        length_unit(std::move(arm.length_unit)),
        densities(std::move(d)),
        solver(manipulator, densities),
        plain_searcher(manipulator, densities) {}
  /// A manipulator with the defaults scaled to its modules (MakeArmModel).
  LoadedManipulator(Manipulator m, SectionDensities d)
      : LoadedManipulator(MakeArmModel(std::move(m)), std::move(d)) {}
  LoadedManipulator(const LoadedManipulator&) = delete;
  LoadedManipulator& operator=(const LoadedManipulator&) = delete;

  /// Attaches the reachability table (once, from any thread): searches use it from then on.
  void AttachReachTable(ReachTable table);
  /// The searcher with the reachability table once attached; until then one that prunes by
  /// distance only (as exact, slower).
  const Searcher& searcher() const {
    const Searcher* s = table_searcher_.load(std::memory_order_acquire);
    return s != nullptr ? *s : plain_searcher;
  }
  bool has_reach_table() const { return table_searcher_.load(std::memory_order_acquire); }
  size_t reach_bytes() const { return has_reach_table() ? reach_->memory_bytes() : 0; }

  const Manipulator manipulator;
  const ArmSettings settings;     ///< Density grid, default tolerance, sectors, L^2.
  const std::string length_unit;  ///< "m" for arms from files, empty for built-in ones.
  const SectionDensities densities;
  const Solver solver;
  const Searcher plain_searcher;

 private:
  std::unique_ptr<const ReachTable> reach_;
  std::unique_ptr<const Searcher> table_searcher_owned_;
  std::atomic<const Searcher*> table_searcher_{nullptr};
};

/// The manipulators a server holds; the first added is the default (ListManipulators lists it
/// first). Immutable once published.
class Catalog {
 public:
  void Add(std::unique_ptr<LoadedManipulator> manipulator);
  /// The manipulator of that name (empty: the default), or nullptr.
  const LoadedManipulator* Find(std::string_view name) const;
  const std::vector<std::unique_ptr<LoadedManipulator>>& manipulators() const {
    return manipulators_;
  }
  size_t density_bytes() const;

 private:
  std::vector<std::unique_ptr<LoadedManipulator>> manipulators_;
};

/// Thread-safe: every public function may be called from any thread.
class Engine {
 public:
  /// @param threads worker threads of SolveBatch (>= 1).
  /// @param map_store where registered maps are also written, and looked for when a solve
  ///        names a map the registry does not hold (after a restart or an eviction); nullptr:
  ///        memory only.
  Engine(const RequestLimits& limits, size_t map_cache_bytes, int threads,
         prometheus::Registry& metrics, std::unique_ptr<MapStore> map_store = nullptr);
  ~Engine();

  /// Makes the manipulators available; until then every solve answers UNAVAILABLE. Once.
  void Publish(std::unique_ptr<const Catalog> catalog);
  bool ready() const { return catalog_.load(std::memory_order_acquire) != nullptr; }
  /// The published catalog, or nullptr.
  const Catalog* catalog() const { return catalog_.load(std::memory_order_acquire); }

  /// @param deadline the call's deadline: it bounds the search's time budget.
  grpc::Status Solve(const v1::SolveRequest& request, v1::SolveResponse* response,
                     std::chrono::system_clock::time_point deadline =
                         std::chrono::system_clock::time_point::max());

  /// One SolvePath call on the calling thread: every waypoint's answer, or DEADLINE_EXCEEDED
  /// when the deadline passes before the last one.
  grpc::Status SolvePath(const v1::SolvePathRequest& request, v1::SolvePathResponse* response,
                         std::chrono::system_clock::time_point deadline =
                             std::chrono::system_clock::time_point::max());

  /// A validated batch with its obstacles resolved, ready to solve in parallel.
  struct BatchJob {
    const LoadedManipulator* manipulator = nullptr;
    BatchQuery query;
    std::shared_ptr<const ObstacleField> obstacles;  // nullptr: free space
  };
  grpc::Status PrepareBatch(const v1::SolveBatchRequest& request, BatchJob* job);
  /// Solves every target of a prepared job on the worker threads, writing results[k] for
  /// target k, then calls `done` once from a worker thread: OK; DEADLINE_EXCEEDED as soon as
  /// `deadline` has passed; CANCELLED as soon as `cancelled()` turns true. Both are checked
  /// before every chunk of targets, so a stopped batch frees the workers within one chunk
  /// (the deadline even before gRPC notices it). `job`, `results` and `cancelled` must stay
  /// valid until `done` runs.
  void RunBatch(const BatchJob& job, v1::SolveBatchResponse* results,
                std::chrono::system_clock::time_point deadline, std::function<bool()> cancelled,
                std::function<void(grpc::Status)> done);

  grpc::Status PutObstacleMap(const v1::PutObstacleMapRequest& request,
                              v1::PutObstacleMapResponse* response);
  grpc::Status GetManipulator(const v1::GetManipulatorRequest& request,
                              v1::Manipulator* response) const;
  grpc::Status ListManipulators(v1::ListManipulatorsResponse* response) const;

  const MapRegistry& maps() const { return maps_; }
  /// The map store, or nullptr without one.
  const MapStore* map_store() const { return map_store_.get(); }
  const RequestLimits& limits() const { return limits_; }
  /// Joins the worker threads after the queued batches; call after the server has stopped.
  void Stop() { pool_.Stop(); }

 private:
  grpc::Status Lookup(const std::string& name, const LoadedManipulator** out) const;
  grpc::Status ResolveObstacles(ObstacleSpec& spec, const LoadedManipulator& manipulator,
                                bool outside_occupied, std::shared_ptr<const ObstacleField>* out);
  // A validated query's manipulator (its settings applied to the query), its present states
  // checked against it, and its obstacles prepared.
  template <typename Query>
  grpc::Status Resolve(Query* query, const LoadedManipulator** manipulator,
                       std::shared_ptr<const ObstacleField>* obstacles);
  // Registers the map of that id from the map store, if it holds a usable file; whether the
  // registry holds the map now.
  bool LoadStoredMap(const Digest& id);

  // The arm's present configuration of a query (validated) and whether to switch fewest.
  struct PresentConfiguration {
    std::span<const int> states;
    bool fewest_switches = false;
    bool plan_transition = false;
  };
  void SolveOne(const LoadedManipulator& manipulator, const Pose2& target,
                const ObstacleField* obstacles, const SearchOptions& options,
                const PresentConfiguration& present, v1::SolveResponse* response);
  // SolveOne with SolveOptions.plan_transition: answers with a safe transition preferred.
  void SolveWithTransition(const LoadedManipulator& manipulator, const Pose2& target,
                           const ObstacleField* obstacles, const SearchOptions& options,
                           const PresentConfiguration& present, v1::SolveResponse* response);
  // The options of a path search from a validated query and the call's deadline.
  static PathOptions ToPathOptions(const PathQuery& query,
                                   std::chrono::system_clock::time_point deadline);
  void WritePath(const LoadedManipulator& manipulator, const PathQuery& query,
                 const PathResult& path, v1::SolvePathResponse* response);
  // Writes a search's answer, its outcome (counted) and its switches.
  void Answer(const LoadedManipulator& manipulator, const Pose2& target,
              const SearchOptions& options, const SearchResult& result,
              std::span<const int> present, bool minimal, v1::SolveResponse* response);

  RequestLimits limits_;
  MapRegistry maps_;
  std::unique_ptr<MapStore> map_store_;
  std::mutex map_load_mutex_;  // one read of a stored map at a time: misses of one id read once
  prometheus::Counter* maps_loaded_from_disk_ = nullptr;
  prometheus::Counter* map_store_write_errors_ = nullptr;
  ThreadPool pool_;
  std::atomic<const Catalog*> catalog_{nullptr};
  std::unique_ptr<const Catalog> owned_catalog_;
  prometheus::Counter* outcome_counters_[5] = {};
};

}  // namespace densik::server
