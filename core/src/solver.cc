#include "densik/solver.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <stdexcept>

namespace densik {

namespace {

// Lexicographic preference of a candidate state for modules before the last.
struct Candidate {
  double score;     // K_o * rho: higher is better
  double strength;  // k_o: lower is better
  double distance;  // squared distance of the distal end to the target: lower is better
  bool BetterThan(const Candidate& other) const {
    if (score != other.score) return score > other.score;
    if (strength != other.strength) return strength < other.strength;
    return distance < other.distance;  // equal: the earlier (lower) state index stays
  }
};

}  // namespace

Solver::Solver(const Manipulator& manipulator, const SectionDensities& densities)
    : manipulator_(manipulator), densities_(densities) {
  if (manipulator.num_modules() > 1 && densities.num_modules() != manipulator.num_modules()) {
    throw std::invalid_argument(
        "solver: densities built for " + std::to_string(densities.num_modules()) +
        " modules, manipulator has " + std::to_string(manipulator.num_modules()));
  }
}

Solution Solver::Solve(const Pose2& target, const ObstacleField* obstacles,
                       const SolveOptions& options) const {
  const auto start = std::chrono::steady_clock::now();
  if (!std::isfinite(target.x()) || !std::isfinite(target.y()) || !std::isfinite(target.theta())) {
    throw std::invalid_argument("solve: target must be finite");
  }
  if (!(options.tolerance >= 0.0)) throw std::invalid_argument("solve: tolerance must be >= 0");
  const int p = manipulator_.num_modules();
  if (obstacles != nullptr && obstacles->num_modules() != p) {
    throw std::invalid_argument("solve: obstacle field was prepared for another manipulator");
  }
  const Avoidance avoidance = obstacles != nullptr ? options.avoidance : Avoidance::kNone;

  Solution solution;
  solution.states.resize(static_cast<size_t>(p));
  solution.frames.resize(static_cast<size_t>(p));
  Pose2 frame = manipulator_.base();

  // Candidate states are scored in chunks so that their density reads overlap.
  constexpr int kChunk = 8;
  Pose2 candidates[kChunk];
  Pose2 relative[kChunk];
  double densities[kChunk];
  std::vector<SectorCounts> counts;
  for (int i = 0; i + 1 < p; ++i) {
    const Module& module = manipulator_.module(i);
    const DensityFunction& rest = densities_.AfterModule(i);
    const int num_states = static_cast<int>(module.states.size());
    int best_state = 0;
    Candidate best{-1.0, 0.0, 0.0};
    Pose2 best_frame;
    if (avoidance != Avoidance::kNone) {
      counts.resize(static_cast<size_t>(num_states));
      obstacles->CountAll(i, frame, avoidance, counts);
    }
    for (int chunk = 0; chunk < num_states; chunk += kChunk) {
      const int n = std::min(kChunk, num_states - chunk);
      for (int k = 0; k < n; ++k) {
        candidates[k] = frame * module.states[static_cast<size_t>(chunk + k)].transform;
        relative[k] = candidates[k].Between(target);
      }
      rest.Lookup(std::span<const Pose2>(relative, static_cast<size_t>(n)),
                  std::span<double>(densities, static_cast<size_t>(n)));
      for (int k = 0; k < n; ++k) {
        const int s = chunk + k;
        double strength = 0.0;
        if (avoidance != Avoidance::kNone) {
          strength = ObstacleStrength(counts[static_cast<size_t>(s)], options.weights, avoidance);
        }
        const double dx = target.x() - candidates[k].x();
        const double dy = target.y() - candidates[k].y();
        const Candidate c{ObstacleFactor(strength) * densities[k], strength, dx * dx + dy * dy};
        if (s == 0 || c.BetterThan(best)) {
          best = c;
          best_state = s;
          best_frame = candidates[k];
        }
      }
    }
    solution.states[static_cast<size_t>(i)] = best_state;
    solution.frames[static_cast<size_t>(i)] = best_frame;
    frame = best_frame;
  }

  // The last module: least error, collision-free states first.
  {
    const Module& module = manipulator_.module(p - 1);
    int best_state = 0;
    bool best_free = false;
    double best_error = std::numeric_limits<double>::infinity();
    Pose2 best_frame;
    for (int s = 0; s < static_cast<int>(module.states.size()); ++s) {
      const ModuleState& state = module.states[static_cast<size_t>(s)];
      const Pose2 candidate = frame * state.transform;
      const double error = PoseError(candidate, target, options.length_scale_squared);
      const bool free = obstacles == nullptr || !obstacles->BodyCollides(p - 1, s, frame);
      if (s == 0 || (free && !best_free) || (free == best_free && error < best_error)) {
        best_state = s;
        best_free = free;
        best_error = error;
        best_frame = candidate;
      }
    }
    solution.states[static_cast<size_t>(p - 1)] = best_state;
    solution.frames[static_cast<size_t>(p - 1)] = best_frame;
    solution.error = best_error;
  }

  solution.end_effector = solution.frames.back();
  if (obstacles != nullptr) {
    Pose2 proximal = manipulator_.base();
    for (int i = 0; i < p; ++i) {
      if (obstacles->BodyCollides(i, solution.states[static_cast<size_t>(i)], proximal)) {
        solution.first_colliding_module = i;
        break;
      }
      proximal = solution.frames[static_cast<size_t>(i)];
    }
  }
  solution.collision_free = solution.first_colliding_module < 0;
  solution.converged = solution.collision_free && solution.error <= options.tolerance;
  solution.solve_time = std::chrono::steady_clock::now() - start;
  return solution;
}

}  // namespace densik
