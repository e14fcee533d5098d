#include "convert.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "densik/v1/wire_enums.h"
#include "densik/v1/wire_geometry.h"

namespace densik::server {

namespace {

grpc::Status Invalid(const std::string& field, const std::string& what) {
  return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT, field + ": " + what);
}

grpc::Status CheckFinite(double value, const std::string& field) {
  if (std::isfinite(value)) return grpc::Status::OK;
  return Invalid(field, fmt::format("must be finite, got {}", value));
}

// `field()` gives the pose's path in the request. It is called only to name a bad value, so
// that a valid pose costs no string: a SolveBatch checks thousands of them.
template <typename FieldName>
grpc::Status ToPoseNamed(const v1::Pose2D& pose, const FieldName& field, Pose2* out) {
  for (auto [value, name] :
       {std::pair{pose.x(), ".x"}, {pose.y(), ".y"}, {pose.theta(), ".theta"}}) {
    if (!std::isfinite(value)) return CheckFinite(value, field() + name);
  }
  *out = Pose2(pose.x(), pose.y(), pose.theta());
  return grpc::Status::OK;
}

// The oneof shared by SolveRequest and SolveBatchRequest.
template <typename Request>
grpc::Status ToObstacles(const Request& request, const RequestLimits& limits, bool outside_occupied,
                         ObstacleSpec* out) {
  switch (request.obstacles_case()) {
    case Request::kGrid:
      out->kind = ObstacleSpec::Kind::kInlineGrid;
      out->grid.emplace();
      return ToGrid(request.grid(), "grid", limits, outside_occupied, &*out->grid);
    case Request::kMapId:
      out->kind = ObstacleSpec::Kind::kMapId;
      return ToMapId(request.map_id(), "map_id", &out->map_id);
    case Request::OBSTACLES_NOT_SET:
      out->kind = ObstacleSpec::Kind::kFreeSpace;
      return grpc::Status::OK;
  }
  return Invalid("obstacles", "unknown oneof case");
}

}  // namespace

grpc::Status ToPose(const v1::Pose2D& pose, std::string_view field, Pose2* out) {
  return ToPoseNamed(
      pose, [field] { return std::string(field); }, out);
}

grpc::Status ToGrid(const v1::OccupancyGrid& grid, const std::string& field,
                    const RequestLimits& limits, bool outside_occupied, OccupancyGrid* out) {
  const double ox = grid.origin().x();
  const double oy = grid.origin().y();
  if (grpc::Status s = CheckFinite(ox, field + ".origin.x"); !s.ok()) return s;
  if (grpc::Status s = CheckFinite(oy, field + ".origin.y"); !s.ok()) return s;
  if (grpc::Status s = CheckFinite(grid.resolution(), field + ".resolution"); !s.ok()) return s;
  if (!(grid.resolution() > 0.0)) {
    return Invalid(field + ".resolution", fmt::format("must be > 0, got {}", grid.resolution()));
  }
  const uint64_t cells = uint64_t{grid.width()} * uint64_t{grid.height()};
  if (cells > static_cast<uint64_t>(limits.max_grid_cells)) {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        fmt::format("{}: {} x {} = {} cells exceed the server's limit of {} (--max-grid-cells)",
                    field, grid.width(), grid.height(), cells, limits.max_grid_cells));
  }
  constexpr uint32_t kMaxSide = std::numeric_limits<int32_t>::max();
  if (grid.width() > kMaxSide || grid.height() > kMaxSide) {
    return Invalid(field, fmt::format("width and height must be at most {}", kMaxSide));
  }
  // ObstacleField pads the grid by its widest sector arm on every side: a very fine
  // resolution turns a small grid into a huge padded one.
  const SectorSpec sectors;
  const double pad = ObstacleField::PadCells(sectors, grid.resolution());
  const double padded = (grid.width() + 2.0 * pad + 2.0) * (grid.height() + 2.0 * pad + 2.0);
  if (padded > static_cast<double>(limits.max_grid_cells)) {
    return grpc::Status(
        grpc::StatusCode::RESOURCE_EXHAUSTED,
        fmt::format("{}.resolution: {} pads the grid to {:.0f} cells, over the server's limit "
                    "of {} (--max-grid-cells)",
                    field, grid.resolution(), padded, limits.max_grid_cells));
  }
  if (grid.cells().size() != cells) {
    return Invalid(field + ".cells",
                   fmt::format("holds {} bytes, but width * height = {} x {} = {}",
                               grid.cells().size(), grid.width(), grid.height(), cells));
  }
  // The far corner must be finite too, or cell coordinates overflow.
  if (!std::isfinite(ox + grid.resolution() * grid.width()) ||
      !std::isfinite(oy + grid.resolution() * grid.height())) {
    return Invalid(field, "origin + resolution * size is not finite");
  }
  const auto* bytes = reinterpret_cast<const uint8_t*>(grid.cells().data());
  *out = OccupancyGrid(Eigen::Vector2d(ox, oy), grid.resolution(), static_cast<int>(grid.width()),
                       static_cast<int>(grid.height()),
                       std::vector<uint8_t>(bytes, bytes + grid.cells().size()), outside_occupied);
  return grpc::Status::OK;
}

grpc::Status ToSearchOptions(const v1::SolveOptions& options, const RequestLimits& limits,
                             SearchOptions* out, bool* outside_occupied) {
  SolveOptions solve;
  const std::optional<Avoidance> avoidance = wire::FromWire(options.avoidance());
  if (!avoidance) {
    return Invalid("options.avoidance", fmt::format("unknown value {}", options.avoidance()));
  }
  solve.avoidance = *avoidance;
  if (options.has_tolerance()) {
    const double tolerance = options.tolerance();
    if (!std::isfinite(tolerance) || tolerance < 0.0) {
      return Invalid("options.tolerance",
                     fmt::format("must be finite and >= 0, got {}", tolerance));
    }
    solve.tolerance = tolerance;
  }
  SearchPreset preset = limits.default_preset;
  switch (options.preset()) {
    case v1::SEARCH_PRESET_UNSPECIFIED:
      break;
    case v1::SEARCH_PRESET_FAST:
      preset = SearchPreset::kFast;
      break;
    case v1::SEARCH_PRESET_BALANCED:
      preset = SearchPreset::kBalanced;
      break;
    case v1::SEARCH_PRESET_EXACT:
      preset = SearchPreset::kExact;
      break;
    default:
      return Invalid("options.preset", fmt::format("unknown value {}", options.preset()));
  }
  SearchOptions search = PresetOptions(preset);
  switch (options.search_mode()) {
    case v1::SEARCH_MODE_UNSPECIFIED:
      break;
    case v1::SEARCH_MODE_GREEDY:
      search.mode = SearchMode::kGreedy;
      break;
    case v1::SEARCH_MODE_DEPTH_FIRST:
      search.mode = SearchMode::kDepthFirst;
      break;
    case v1::SEARCH_MODE_BEAM:
      search.mode = SearchMode::kBeam;
      break;
    default:
      return Invalid("options.search_mode", fmt::format("unknown value {}", options.search_mode()));
  }
  if (options.has_beam_width()) {
    if (options.beam_width() < 1) {
      return Invalid("options.beam_width",
                     fmt::format("must be >= 1, got {}", options.beam_width()));
    }
    if (options.beam_width() > limits.max_beam_width) {
      return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                          fmt::format("options.beam_width: {} exceeds the server's limit of {}",
                                      options.beam_width(), limits.max_beam_width));
    }
    search.beam_width = options.beam_width();
  }
  if (options.has_node_budget()) {
    if (options.node_budget() < 0) {
      return Invalid("options.node_budget",
                     fmt::format("must be >= 0 (0: no bound), got {}", options.node_budget()));
    }
    search.node_budget = options.node_budget();
  }
  if (options.has_ordered_nodes()) {
    if (options.ordered_nodes() < 0) {
      return Invalid("options.ordered_nodes",
                     fmt::format("must be >= 0 (0: all ordered), got {}", options.ordered_nodes()));
    }
    search.ordered_nodes = options.ordered_nodes();
  }
  double budget_ms = limits.default_time_budget_ms;
  if (options.has_time_budget_ms()) {
    budget_ms = options.time_budget_ms();
    if (!std::isfinite(budget_ms) || budget_ms <= 0.0) {
      return Invalid("options.time_budget_ms",
                     fmt::format("must be finite and > 0, got {}", budget_ms));
    }
    if (budget_ms > limits.max_time_budget_ms) {
      return grpc::Status(
          grpc::StatusCode::RESOURCE_EXHAUSTED,
          fmt::format("options.time_budget_ms: {} ms exceeds the server's limit of {} ms "
                      "(--max-time-budget-ms)",
                      budget_ms, limits.max_time_budget_ms));
    }
  }
  // Every search is bounded in time: no request can hold a worker for longer.
  search.time_budget = std::chrono::nanoseconds(static_cast<int64_t>(budget_ms * 1e6));
  search.solve = solve;
  *out = search;
  *outside_occupied = options.outside_occupied();
  return grpc::Status::OK;
}

grpc::Status ToMapId(const std::string& map_id, const std::string& field, Digest* out) {
  std::optional<Digest> digest = ParseHexDigest(map_id);
  if (!digest) {
    return Invalid(field, fmt::format("expected 64 lowercase hexadecimal digits (the id "
                                      "PutObstacleMap returned), got {} characters",
                                      map_id.size()));
  }
  *out = *digest;
  return grpc::Status::OK;
}

grpc::Status ToSolveQuery(const v1::SolveRequest& request, const RequestLimits& limits,
                          SolveQuery* out) {
  out->manipulator = request.manipulator();
  if (!request.has_target()) return Invalid("target", "required");
  if (grpc::Status s = ToPose(request.target(), "target", &out->target); !s.ok()) return s;
  if (grpc::Status s =
          ToSearchOptions(request.options(), limits, &out->options, &out->outside_occupied);
      !s.ok()) {
    return s;
  }
  return ToObstacles(request, limits, out->outside_occupied, &out->obstacles);
}

grpc::Status ToBatchQuery(const v1::SolveBatchRequest& request, const RequestLimits& limits,
                          BatchQuery* out) {
  out->manipulator = request.manipulator();
  if (request.targets_size() == 0) {
    return Invalid("targets", "empty batch; send at least one target");
  }
  if (request.targets_size() > limits.max_batch) {
    return grpc::Status(grpc::StatusCode::RESOURCE_EXHAUSTED,
                        fmt::format("targets: {} targets exceed the server's batch limit of {} "
                                    "(--max-batch)",
                                    request.targets_size(), limits.max_batch));
  }
  out->targets.resize(static_cast<size_t>(request.targets_size()));
  for (int k = 0; k < request.targets_size(); ++k) {
    if (grpc::Status s = ToPoseNamed(
            request.targets(k), [k] { return fmt::format("targets[{}]", k); },
            &out->targets[static_cast<size_t>(k)]);
        !s.ok()) {
      return s;
    }
  }
  if (grpc::Status s =
          ToSearchOptions(request.options(), limits, &out->options, &out->outside_occupied);
      !s.ok()) {
    return s;
  }
  return ToObstacles(request, limits, out->outside_occupied, &out->obstacles);
}

void FromSolution(const Solution& solution, v1::Outcome outcome, v1::SolveResponse* out) {
  out->mutable_states()->Assign(solution.states.begin(), solution.states.end());
  google::protobuf::RepeatedField<double>& frames = *out->mutable_frames();
  // Reserved, then appended: no zero fill of values written right after.
  frames.Clear();
  frames.Reserve(3 * static_cast<int>(solution.frames.size()));
  for (const Pose2& frame : solution.frames) {
    frames.AddAlreadyReserved(frame.x());
    frames.AddAlreadyReserved(frame.y());
    frames.AddAlreadyReserved(frame.theta());
  }
  wire::ToWire(solution.end_effector, out->mutable_end_effector());
  out->set_error(solution.error);
  out->set_collision_free(solution.collision_free);
  out->set_converged(solution.converged);
  out->set_solve_time_us(std::chrono::duration<double, std::micro>(solution.solve_time).count());
  out->set_outcome(outcome);
  out->set_first_colliding_module(solution.first_colliding_module);
}

v1::Verdict ToProtoVerdict(Verdict verdict) {
  switch (verdict) {
    case Verdict::kConverged:
      return v1::VERDICT_CONVERGED;
    case Verdict::kNotFound:
      return v1::VERDICT_NOT_FOUND;
    case Verdict::kUnreachable:
      return v1::VERDICT_UNREACHABLE;
    case Verdict::kBlocked:
      return v1::VERDICT_BLOCKED;
  }
  return v1::VERDICT_UNSPECIFIED;
}

void FromManipulator(const Manipulator& manipulator, const SectionDensities& densities,
                     bool is_default, v1::Manipulator* out) {
  out->set_name(manipulator.name());
  wire::ToWire(manipulator.base(), out->mutable_base());
  for (const Module& module : manipulator.modules()) {
    v1::Module* m = out->add_modules();
    m->set_kind(module.kind);
    for (const ModuleState& state : module.states) {
      v1::ModuleState* s = m->add_states();
      wire::ToWire(state.transform, s->mutable_transform());
      for (const Eigen::Vector2d& p : state.body) {
        v1::Point2D* q = s->add_body();
        q->set_x(p.x());
        q->set_y(p.y());
      }
    }
  }
  out->set_reach(manipulator.Reach());
  out->mutable_density_grid()->set_cell_size(densities.spec().cell_size);
  out->mutable_density_grid()->set_orientation_bins(densities.spec().orientation_bins);
  out->set_density_bytes(densities.memory_bytes());
  out->set_is_default(is_default);
}

}  // namespace densik::server
