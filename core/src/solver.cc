#include "densik/solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

namespace densik {

namespace {

// Distances closer than this (squared length units) are a tie: mirror-image candidates are
// equally far from the target up to rounding, and rounding must not pick between them.
constexpr double kDistanceTie = 1e-9;

// Lexicographic preference of a candidate state for modules before the last.
struct Candidate {
  double score;     // K_o * rho: higher is better
  double strength;  // k_o: lower is better
  double distance;  // squared distance of the distal end to the target: lower is better
  bool BetterThan(const Candidate& other) const {
    if (score != other.score) return score > other.score;
    if (strength != other.strength) return strength < other.strength;
    return distance < other.distance - kDistanceTie;  // a tie: the lower state index wins
  }
};

// Largest K_o = 1 / k_o that the weights allow (1 when nothing is counted).
double MaxObstacleFactor(const SectorWeights& w, Avoidance avoidance) {
  double smallest = std::numeric_limits<double>::infinity();
  auto consider = [&smallest](double weight) {
    if (weight > 0.0) smallest = std::min(smallest, weight);
  };
  if (avoidance != Avoidance::kNone) consider(w.a);
  if (avoidance == Avoidance::kAB || avoidance == Avoidance::kABC) consider(w.b);
  if (avoidance == Avoidance::kABC) consider(w.c);
  return std::max(1.0, 1.0 / smallest);
}

// Whether the modules' state transforms are the same doubles, state by state.
bool SameTransforms(const Module& a, const Module& b) {
  if (a.states.size() != b.states.size()) return false;
  for (size_t s = 0; s < a.states.size(); ++s) {
    const Pose2& u = a.states[s].transform;
    const Pose2& v = b.states[s].transform;
    if (u.x() != v.x() || u.y() != v.y() || u.theta() != v.theta() ||
        u.cos_theta() != v.cos_theta() || u.sin_theta() != v.sin_theta()) {
      return false;
    }
  }
  return true;
}

// Scratch space reused across solves on this thread (no allocation on the hot path).
struct Scratch {
  std::vector<Pose2> relative;
  std::vector<double> densities;
  std::vector<int> order;
  std::vector<std::pair<double, int>> by_error;
};

Scratch& ThreadScratch(size_t max_states) {
  thread_local Scratch scratch;
  if (scratch.order.size() < max_states) {
    scratch.relative.resize(max_states);
    scratch.densities.resize(max_states);
    scratch.order.resize(max_states);
    scratch.by_error.reserve(max_states);
  }
  return scratch;
}

// @throws std::invalid_argument as Solver::Solve documents.
void ValidateSolveInputs(const Pose2& target, const ObstacleField* obstacles,
                         const SolveOptions& options, int num_modules) {
  if (!std::isfinite(target.x()) || !std::isfinite(target.y()) || !std::isfinite(target.theta())) {
    throw std::invalid_argument("solve: target must be finite");
  }
  if (options.base && (!std::isfinite(options.base->x()) || !std::isfinite(options.base->y()) ||
                       !std::isfinite(options.base->theta()))) {
    throw std::invalid_argument("solve: base must be finite");
  }
  if (!(options.tolerance >= 0.0)) throw std::invalid_argument("solve: tolerance must be >= 0");
  for (const double w : {options.weights.a, options.weights.b, options.weights.c}) {
    if (!(w >= 0.0) || !std::isfinite(w)) {
      throw std::invalid_argument("solve: sector weights must be finite and >= 0");
    }
  }
  if (!(options.length_scale_squared >= 0.0) || !std::isfinite(options.length_scale_squared)) {
    throw std::invalid_argument("solve: length_scale_squared must be finite and >= 0");
  }
  if (obstacles != nullptr && obstacles->num_modules() != num_modules) {
    throw std::invalid_argument("solve: obstacle field was prepared for another manipulator");
  }
}

// The candidate states of one module before the last, in scratch space. Raw pointers: the
// compiler cannot prove that stores through vectors leave their own bookkeeping alone, and
// would reload it on every access.
struct Candidates {
  Pose2* relative;  // the target seen from each state's distal frame
  double* density;  // rho of the modules after this one at relative[s]
  int* order;       // the states in the order they are scored
  size_t count;
};

// Fills the relative targets and their densities, in state order. The target is seen from the
// module's proximal frame, then from each candidate's distal frame:
// T_s^-1 (F^-1 H_d) = (F T_s)^-1 H_d, without forming F T_s for every candidate.
void LookUpCandidates(const DensityFunction& rest, const Pose2* transforms,
                      const Pose2& local_target, Candidates& c) {
  for (size_t s = 0; s < c.count; ++s) {
    c.relative[s] = transforms[s].Between(local_target);
    c.order[s] = static_cast<int>(s);
  }
  // One batched lookup: the density reads of all candidates overlap.
  rest.Lookup(std::span<const Pose2>(c.relative, c.count), std::span<double>(c.density, c.count));
}

// Candidates in order of density, so that scoring may stop early (see BestState). Insertion
// sort: a handful of states, stable (ties keep the lower index first), no allocation.
void SortByDensity(Candidates& c) {
  for (size_t k = 1; k < c.count; ++k) {
    const int s = c.order[k];
    size_t j = k;
    for (; j > 0 && c.density[c.order[j - 1]] < c.density[s]; --j) c.order[j] = c.order[j - 1];
    c.order[j] = s;
  }
}

// What scoring a module's candidates needs beyond the candidates themselves.
struct ScoringContext {
  const ObstacleField* obstacles;
  Avoidance avoidance;
  const SectorWeights& weights;
  double max_factor;  // no obstacle factor exceeds this (MaxObstacleFactor)
};

// Candidate state s of module i, whose proximal frame is `frame`, on every key of the choice.
Candidate Score(const ScoringContext& ctx, int i, int s, const Pose2& frame, double density,
                const Pose2& local_target, const Pose2& transform) {
  double strength = 0.0;
  if (ctx.avoidance != Avoidance::kNone) {
    strength = ObstacleStrength(ctx.obstacles->Count(i, s, frame, ctx.avoidance), ctx.weights,
                                ctx.avoidance);
  }
  // Distance of the candidate's distal end to the target, measured in the proximal frame
  // (rigid motions keep distances).
  const double dx = local_target.x() - transform.x();
  const double dy = local_target.y() - transform.y();
  return Candidate{ObstacleFactor(strength) * density, strength, dx * dx + dy * dy};
}

// The state module i takes (eq. 13). Since score = K_o * rho <= max_factor * rho, once a
// candidate's bound falls below the best score no later one in order of density can win, and
// their sectors are never counted: the answer is that of scoring every candidate, for less
// work. Without avoidance every factor is 1 and the first candidate already wins but for ties,
// so the order only matters with obstacles.
int BestState(const ScoringContext& ctx, int i, const Pose2& frame, const Pose2* transforms,
              const Pose2& local_target, const Candidates& c) {
  int best_state = -1;
  Candidate best{0.0, 0.0, 0.0};
  for (size_t k = 0; k < c.count; ++k) {
    const int s = c.order[k];
    const double density = c.density[s];
    if (best_state >= 0 && ctx.max_factor * density < best.score) {
      if (ctx.avoidance != Avoidance::kNone) break;  // sorted: no later candidate can win
      continue;
    }
    const Candidate candidate = Score(ctx, i, s, frame, density, local_target, transforms[s]);
    // Equal on every key: the lower state index wins.
    if (best_state < 0 || candidate.BetterThan(best) ||
        (!best.BetterThan(candidate) && s < best_state)) {
      best = candidate;
      best_state = s;
    }
  }
  return best_state;
}

// The last module's choice and whether its body is collision-free.
struct LastChoice {
  int state;
  bool collision_free;
};

// The least error among states whose body is collision-free, or the least error when none is.
// States are tried in order of error so that the (costlier) exact body test usually runs once
// or twice.
LastChoice ChooseLastState(int module, const Pose2& frame, const Pose2* transforms, int num_states,
                           const Pose2& target, const ObstacleField* obstacles,
                           double length_scale_squared,
                           std::vector<std::pair<double, int>>& by_error) {
  by_error.clear();
  for (int s = 0; s < num_states; ++s) {
    const Pose2 end = frame * transforms[s];
    by_error.emplace_back(PoseError(end, target, length_scale_squared), s);
  }
  std::sort(by_error.begin(), by_error.end());  // ties: the lower state index first
  if (obstacles == nullptr) return {by_error.front().second, true};
  for (const auto& [error, s] : by_error) {
    if (!obstacles->BodyCollides(module, s, frame)) return {s, true};
  }
  return {by_error.front().second, false};
}

// The fields that follow from the states, the frames and the first colliding module.
void Conclude(const Pose2& target, const SolveOptions& options, Solution& solution) {
  solution.end_effector = solution.frames.back();
  solution.error = PoseError(solution.end_effector, target, options.length_scale_squared);
  solution.collision_free = solution.first_colliding_module < 0;
  solution.converged = solution.collision_free && solution.error <= options.tolerance;
}

}  // namespace

Solver::Solver(const Manipulator& manipulator, const SectionDensities& densities)
    : manipulator_(manipulator), densities_(densities) {
  for (const Module& m : manipulator.modules())
    max_states_ = std::max(max_states_, m.states.size());
  const int p = manipulator.num_modules();
  for (int i = 0; i < p; ++i) {
    const std::vector<ModuleState>& states = manipulator.module(i).states;
    num_states_.push_back(states.size());
    // The row of an earlier module with bit-identical transforms (so that answers do not
    // change), else a new row. Module::SameStatesAs compares within a tolerance, and bodies.
    const size_t rows = transforms_.size() / max_states_;
    size_t row = rows;
    for (int j = 0; j < i && row == rows; ++j) {
      if (SameTransforms(manipulator.module(j), manipulator.module(i))) {
        row = transform_row_[static_cast<size_t>(j)];
      }
    }
    if (row == rows) {
      transforms_.resize(transforms_.size() + max_states_);
      for (size_t s = 0; s < states.size(); ++s) {
        transforms_[row * max_states_ + s] = states[s].transform;
      }
    }
    transform_row_.push_back(row);
  }
  if (p > 1 && densities.model_fingerprint() != ModelFingerprint(manipulator)) {
    throw std::invalid_argument("solver: the densities were built for another manipulator (" +
                                std::to_string(densities.num_modules()) + " modules) than " +
                                manipulator.name());
  }
}

Solution Solver::Solve(const Pose2& target, const ObstacleField* obstacles,
                       const SolveOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  const int p = manipulator_.num_modules();
  ValidateSolveInputs(target, obstacles, options, p);
  const Avoidance avoidance = obstacles != nullptr ? options.avoidance : Avoidance::kNone;

  Solution solution;
  solution.states.resize(static_cast<size_t>(p));
  solution.frames.resize(static_cast<size_t>(p));
  Pose2 frame = options.base.value_or(manipulator_.base());
  Scratch& scratch = ThreadScratch(max_states_);
  // No obstacle factor exceeds max_factor: counts are whole numbers, so a positive strength is
  // at least the smallest positive weight in use.
  const ScoringContext scoring{obstacles, avoidance, options.weights,
                               MaxObstacleFactor(options.weights, avoidance)};
  auto transforms_of = [this](int i) {
    return &transforms_[transform_row_[static_cast<size_t>(i)] * max_states_];
  };

  for (int i = 0; i + 1 < p; ++i) {
    Candidates candidates{scratch.relative.data(), scratch.densities.data(), scratch.order.data(),
                          num_states_[static_cast<size_t>(i)]};
    const Pose2* const transforms = transforms_of(i);
    const Pose2 local_target = frame.Between(target);
    LookUpCandidates(densities_.AfterModule(i), transforms, local_target, candidates);
    if (avoidance != Avoidance::kNone) SortByDensity(candidates);
    const int best_state = BestState(scoring, i, frame, transforms, local_target, candidates);
    solution.states[static_cast<size_t>(i)] = best_state;
    // The verdict on the chosen body, here rather than after the pass: its sector data and
    // the map around it were just read, and nothing below waits for the answer, so the test
    // overlaps the next module's density reads. Only the first colliding module is reported.
    if (obstacles != nullptr && solution.first_colliding_module < 0 &&
        obstacles->BodyCollides(i, best_state, frame)) {
      solution.first_colliding_module = i;
    }
    solution.frames[static_cast<size_t>(i)] = frame * transforms[best_state];
    frame = solution.frames[static_cast<size_t>(i)];
  }

  const Pose2* const last_transforms = transforms_of(p - 1);
  const LastChoice last = ChooseLastState(
      p - 1, frame, last_transforms, static_cast<int>(num_states_[static_cast<size_t>(p - 1)]),
      target, obstacles, options.length_scale_squared, scratch.by_error);
  solution.states[static_cast<size_t>(p - 1)] = last.state;
  solution.frames[static_cast<size_t>(p - 1)] = frame * last_transforms[last.state];
  if (solution.first_colliding_module < 0 && !last.collision_free) {
    solution.first_colliding_module = p - 1;
  }
  Conclude(target, options, solution);
  solution.solve_time = std::chrono::steady_clock::now() - start;
  return solution;
}

}  // namespace densik
