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
  if (manipulator.num_modules() > 1 &&
      densities.model_fingerprint() != ModelFingerprint(manipulator)) {
    throw std::invalid_argument("solver: the densities were built for another manipulator (" +
                                std::to_string(densities.num_modules()) + " modules) than " +
                                manipulator.name());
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

  // The last module: the least error among states whose body is collision-free, or the least
  // error when none is. States are tried in order of error so that the (costlier) exact body
  // test usually runs once or twice.
  bool last_free = true;
  {
    const Module& module = manipulator_.module(p - 1);
    const int num_states = static_cast<int>(module.states.size());
    std::vector<std::pair<double, int>> by_error;
    by_error.reserve(static_cast<size_t>(num_states));
    for (int s = 0; s < num_states; ++s) {
      const Pose2 end = frame * module.states[static_cast<size_t>(s)].transform;
      by_error.emplace_back(PoseError(end, target, options.length_scale_squared), s);
    }
    std::sort(by_error.begin(), by_error.end());  // ties: the lower state index first
    int chosen = by_error.front().second;
    if (obstacles != nullptr) {
      last_free = false;
      for (const auto& [error, s] : by_error) {
        if (!obstacles->BodyCollides(p - 1, s, frame)) {
          chosen = s;
          last_free = true;
          break;
        }
      }
    }
    solution.states[static_cast<size_t>(p - 1)] = chosen;
    solution.frames[static_cast<size_t>(p - 1)] =
        frame * module.states[static_cast<size_t>(chosen)].transform;
    solution.error = PoseError(solution.frames.back(), target, options.length_scale_squared);
  }

  solution.end_effector = solution.frames.back();
  if (obstacles != nullptr) {
    Pose2 proximal = manipulator_.base();
    for (int i = 0; i + 1 < p; ++i) {
      if (obstacles->BodyCollides(i, solution.states[static_cast<size_t>(i)], proximal)) {
        solution.first_colliding_module = i;
        break;
      }
      proximal = solution.frames[static_cast<size_t>(i)];
    }
    if (solution.first_colliding_module < 0 && !last_free) solution.first_colliding_module = p - 1;
  }
  solution.collision_free = solution.first_colliding_module < 0;
  solution.converged = solution.collision_free && solution.error <= options.tolerance;
  solution.solve_time = std::chrono::steady_clock::now() - start;
  return solution;
}

}  // namespace densik
