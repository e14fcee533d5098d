#include "densik/wire/request_validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>

#include "densik/sectors.h"
#include "densik/wire/enums.h"
#include "densik/wire/error_reason.h"

namespace densik::wire {

namespace {

grpc::Status Invalid(const std::string& field, const std::string& what) {
  return MakeFieldError(grpc::StatusCode::INVALID_ARGUMENT, ErrorReason::kInvalidField, field,
                        what);
}

// A field over one of the server's limits.
template <typename Limit>
grpc::Status OverLimit(const std::string& field, const std::string& what, Limit limit) {
  return MakeFieldError(grpc::StatusCode::RESOURCE_EXHAUSTED, ErrorReason::kLimitExceeded, field,
                        what, {{"limit", fmt::format("{}", limit)}});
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

// The optional base shared by SolveRequest and SolveBatchRequest.
template <typename Request>
grpc::Status ToBase(const Request& request, SolveOptions* out) {
  out->base.reset();
  if (!request.has_base()) return grpc::Status::OK;
  Pose2 base;
  if (grpc::Status s = ToPoseNamed(
          request.base(), [] { return std::string("base"); }, &base);
      !s.ok()) {
    return s;
  }
  out->base = base;
  return grpc::Status::OK;
}

// The present configuration and the objective that needs it. Its length and ranges depend on
// the manipulator: CheckCurrentStates.
template <typename Request, typename Query>
grpc::Status ToCurrentStates(const Request& request, Query* out) {
  std::vector<int>* current = &out->current_states;
  bool* fewest_switches = &out->fewest_switches;
  const v1::Objective objective = request.options().objective();
  if (!v1::Objective_IsValid(objective)) {
    return Invalid("options.objective",
                   fmt::format("unknown value {}", static_cast<int>(objective)));
  }
  *fewest_switches = objective == v1::OBJECTIVE_FEWEST_SWITCHES;
  if (*fewest_switches && request.current_states().empty()) {
    return Invalid("current_states",
                   "required by options.objective OBJECTIVE_FEWEST_SWITCHES: the arm's present "
                   "state of every module");
  }
  out->plan_transition = request.options().plan_transition();
  if (out->plan_transition && request.current_states().empty()) {
    return Invalid("current_states",
                   "required by options.plan_transition: the arm's present state of every "
                   "module, where the transition starts");
  }
  current->assign(request.current_states().begin(), request.current_states().end());
  return grpc::Status::OK;
}

}  // namespace

grpc::Status CheckCurrentStates(std::span<const int> current, const Manipulator& manipulator) {
  if (current.empty()) return grpc::Status::OK;
  if (static_cast<int>(current.size()) != manipulator.num_modules()) {
    return Invalid("current_states",
                   fmt::format("{} states for the {} modules of {}", current.size(),
                               manipulator.num_modules(), manipulator.name()));
  }
  for (int i = 0; i < manipulator.num_modules(); ++i) {
    const int state = current[static_cast<size_t>(i)];
    const int states = static_cast<int>(manipulator.module(i).states.size());
    if (state < 0 || state >= states) {
      return Invalid(
          fmt::format("current_states[{}]", i),
          fmt::format("state {} out of range: module {} has states 0 to {}", state, i, states - 1));
    }
  }
  return grpc::Status::OK;
}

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
  if (grpc::Status s = CheckFinite(grid.yaw(), field + ".yaw"); !s.ok()) return s;
  const uint64_t cells = uint64_t{grid.width()} * uint64_t{grid.height()};
  if (cells > static_cast<uint64_t>(limits.max_grid_cells)) {
    return OverLimit(field,
                     fmt::format("{} x {} = {} cells exceed the server's limit of {} "
                                 "(--max-grid-cells)",
                                 grid.width(), grid.height(), cells, limits.max_grid_cells),
                     limits.max_grid_cells);
  }
  constexpr uint32_t kMaxSide = std::numeric_limits<int32_t>::max();
  if (grid.width() > kMaxSide || grid.height() > kMaxSide) {
    return Invalid(field, fmt::format("width and height must be at most {}", kMaxSide));
  }
  // ObstacleField pads the grid by its widest sector arm on every side: a very fine
  // resolution turns a small grid into a huge padded one.
  const double pad = ObstacleField::PadCells(limits.widest_sectors, grid.resolution());
  const double padded = (grid.width() + 2.0 * pad + 2.0) * (grid.height() + 2.0 * pad + 2.0);
  if (padded > static_cast<double>(limits.max_grid_cells)) {
    return OverLimit(field + ".resolution",
                     fmt::format("{} pads the grid to {:.0f} cells, over the server's limit "
                                 "of {} (--max-grid-cells)",
                                 grid.resolution(), padded, limits.max_grid_cells),
                     limits.max_grid_cells);
  }
  if (grid.cells().size() != cells) {
    return Invalid(field + ".cells",
                   fmt::format("holds {} bytes, but width * height = {} x {} = {}",
                               grid.cells().size(), grid.width(), grid.height(), cells));
  }
  // The far corner must be finite too, or cell coordinates overflow.
  if (!std::isfinite(ox + grid.resolution() * grid.width()) ||
      !std::isfinite(oy + grid.resolution() * grid.height()) ||
      !std::isfinite(std::abs(ox) + std::abs(oy) +
                     grid.resolution() * (static_cast<double>(grid.width()) + grid.height()))) {
    return Invalid(field, "origin + resolution * size is not finite");
  }
  const auto* bytes = reinterpret_cast<const uint8_t*>(grid.cells().data());
  *out = OccupancyGrid(Eigen::Vector2d(ox, oy), grid.resolution(), static_cast<int>(grid.width()),
                       static_cast<int>(grid.height()),
                       std::vector<uint8_t>(bytes, bytes + grid.cells().size()), outside_occupied,
                       grid.yaw());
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
  if (!IsKnown(options.preset())) {
    return Invalid("options.preset", fmt::format("unknown value {}", options.preset()));
  }
  SearchOptions search = PresetOptions(FromWire(options.preset()).value_or(limits.default_preset));
  if (!IsKnown(options.search_mode())) {
    return Invalid("options.search_mode", fmt::format("unknown value {}", options.search_mode()));
  }
  if (const std::optional<SearchMode> mode = FromWire(options.search_mode())) search.mode = *mode;
  if (options.has_beam_width()) {
    if (options.beam_width() < 1) {
      return Invalid("options.beam_width",
                     fmt::format("must be >= 1, got {}", options.beam_width()));
    }
    if (options.beam_width() > limits.max_beam_width) {
      return OverLimit("options.beam_width",
                       fmt::format("{} exceeds the server's limit of {}", options.beam_width(),
                                   limits.max_beam_width),
                       limits.max_beam_width);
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
      return OverLimit("options.time_budget_ms",
                       fmt::format("{} ms exceeds the server's limit of {} ms "
                                   "(--max-time-budget-ms)",
                                   budget_ms, limits.max_time_budget_ms),
                       limits.max_time_budget_ms);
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

// The fields a Solve and a SolveBatch request share: options, base and obstacles.
template <typename Request, typename Query>
grpc::Status ToSharedFields(const Request& request, const RequestLimits& limits, Query* out) {
  if (grpc::Status s =
          ToSearchOptions(request.options(), limits, &out->options, &out->outside_occupied);
      !s.ok()) {
    return s;
  }
  out->tolerance_set = request.options().has_tolerance();
  if (grpc::Status s = ToBase(request, &out->options.solve); !s.ok()) return s;
  if (grpc::Status s = ToCurrentStates(request, out); !s.ok()) {
    return s;
  }
  return ToObstacles(request, limits, out->outside_occupied, &out->obstacles);
}

grpc::Status ToSolveQuery(const v1::SolveRequest& request, const RequestLimits& limits,
                          SolveQuery* out) {
  out->manipulator = request.manipulator();
  if (!request.has_target()) return Invalid("target", "required");
  if (grpc::Status s = ToPose(request.target(), "target", &out->target); !s.ok()) return s;
  return ToSharedFields(request, limits, out);
}

namespace {

// A list of poses (SolveBatch's targets, SolvePath's waypoints): at least one, at most the
// batch limit, every one finite.
grpc::Status ToPoseList(const google::protobuf::RepeatedPtrField<v1::Pose2D>& poses,
                        const char* field, const char* what, const RequestLimits& limits,
                        std::vector<Pose2>* out) {
  if (poses.empty()) return Invalid(field, fmt::format("empty; send at least one {}", what));
  if (poses.size() > limits.max_batch) {
    return OverLimit(field,
                     fmt::format("{} {}s exceed the server's batch limit of {} (--max-batch)",
                                 poses.size(), what, limits.max_batch),
                     limits.max_batch);
  }
  out->resize(static_cast<size_t>(poses.size()));
  for (int k = 0; k < poses.size(); ++k) {
    if (grpc::Status s = ToPoseNamed(
            poses[k], [field, k] { return fmt::format("{}[{}]", field, k); },
            &(*out)[static_cast<size_t>(k)]);
        !s.ok()) {
      return s;
    }
  }
  return grpc::Status::OK;
}

}  // namespace

grpc::Status ToBatchQuery(const v1::SolveBatchRequest& request, const RequestLimits& limits,
                          BatchQuery* out) {
  out->manipulator = request.manipulator();
  if (grpc::Status s = ToPoseList(request.targets(), "targets", "target", limits, &out->targets);
      !s.ok()) {
    return s;
  }
  return ToSharedFields(request, limits, out);
}

grpc::Status ToPathQuery(const v1::SolvePathRequest& request, const RequestLimits& limits,
                         PathQuery* out) {
  out->manipulator = request.manipulator();
  if (grpc::Status s =
          ToPoseList(request.waypoints(), "waypoints", "waypoint", limits, &out->targets);
      !s.ok()) {
    return s;
  }
  if (request.current_states().empty()) {
    return Invalid("current_states", "required: the arm's configuration at the start of the path");
  }
  if (request.has_candidates() &&
      (request.candidates() < 1 || request.candidates() > kMaxPathCandidates)) {
    return Invalid("candidates",
                   fmt::format("{} is outside 1 to {}", request.candidates(), kMaxPathCandidates));
  }
  out->candidates = request.has_candidates() ? request.candidates() : 4;
  return ToSharedFields(request, limits, out);
}

grpc::Status ToUploadedGrid(const v1::PutObstacleMapRequest& request, const RequestLimits& limits,
                            OccupancyGrid* out) {
  if (!request.has_grid()) return Invalid("grid", "required");
  return ToGrid(request.grid(), "grid", limits, false, out);
}

}  // namespace densik::wire
