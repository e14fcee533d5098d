#include "densik/path_search.h"

#include <algorithm>
#include <map>
#include <memory>
#include <stdexcept>
#include <utility>

#include "densik/fewest_switches.h"

namespace densik {

namespace {

using Clock = std::chrono::steady_clock;

// One kept configuration after a waypoint.
struct Node {
  std::vector<int> states;
  int cost = 0;     // switches from the start along the chain to it
  int parent = -1;  // index in the previous layer
  // On the chain that takes the fewest switches from each waypoint to the next: always kept,
  // so that the path found never switches more than following the path greedily.
  bool greedy = false;
  // The waypoint did not converge: the arm stays (states are the parent's).
  bool stayed = false;
  SearchResult search;
  std::shared_ptr<const Transition> transition;  // from the parent's states
};
using Layer = std::vector<Node>;

class PathSearch {
 public:
  PathSearch(const Searcher& searcher, const ObstacleField* obstacles, const PathOptions& options)
      : searcher_(searcher), obstacles_(obstacles), options_(options) {}

  PathResult Run(std::span<const Pose2> waypoints, std::span<const int> start) {
    std::vector<Layer> layers(1);
    Node origin;
    origin.states.assign(start.begin(), start.end());
    origin.greedy = true;
    layers[0].push_back(std::move(origin));
    PathResult result;
    for (const Pose2& target : waypoints) {
      if (Expired()) {
        result.complete = false;
        break;
      }
      Layer next = Expand(layers.back(), target);
      if (Expired()) {  // a waypoint cut short by the deadline is not an answer
        result.complete = false;
        break;
      }
      layers.push_back(std::move(next));
    }
    Backtrack(layers, &result);
    return result;
  }

 private:
  bool Expired() const { return Clock::now() > options_.deadline; }

  // The search options with the time budget cut to what is left before the deadline.
  SearchOptions Budgeted() const {
    SearchOptions o = options_.search;
    if (options_.deadline == Clock::time_point::max()) return o;
    const auto left = std::max(
        std::chrono::nanoseconds(1),
        std::chrono::duration_cast<std::chrono::nanoseconds>(options_.deadline - Clock::now()));
    o.time_budget = o.time_budget.count() > 0 ? std::min(o.time_budget, left) : left;
    return o;
  }

  std::shared_ptr<const Transition> Plan(const std::vector<int>& from, std::span<const int> to) {
    auto key = std::make_pair(from, std::vector<int>(to.begin(), to.end()));
    auto it = plans_.find(key);
    if (it != plans_.end()) return it->second;
    TransitionOptions t = options_.transition;
    if (options_.deadline != Clock::time_point::max()) t.time_budget = Budgeted().time_budget;
    const Manipulator& arm = searcher_.solver().manipulator();
    const Pose2 base = options_.search.solve.base.value_or(arm.base());
    auto plan =
        std::make_shared<const Transition>(PlanTransition(obstacles_, arm, from, to, base, t));
    return plans_.emplace(std::move(key), std::move(plan)).first->second;
  }

  // Candidates for one waypoint: the fewest-switches answer from every kept configuration, and
  // from the cheapest also the next distinct ones; then the cheapest parent of each.
  Layer Expand(const Layer& previous, const Pose2& target) {
    plans_.clear();
    Layer next;
    std::optional<SearchResult> best_effort;
    for (size_t j = 0; j < previous.size() && !Expired(); ++j) {
      const int wanted = j == 0 ? options_.candidates : 1;
      std::vector<std::vector<int>> found;
      for (int c = 0; c < wanted && !Expired(); ++c) {
        const ConfigurationFilter accept = [&](std::span<const int> s) {
          for (const auto& f : found) {
            if (std::equal(s.begin(), s.end(), f.begin(), f.end())) return false;
          }
          return !options_.plan_transitions ||
                 Plan(previous[j].states, s)->status == TransitionStatus::kSafe;
        };
        SwitchSearchResult r = SearchFewestSwitches(searcher_, target, obstacles_, Budgeted(),
                                                    previous[j].states, accept);
        if (!r.search.solution.converged || !r.accepted) {
          if (!best_effort) best_effort = std::move(r.search);
          break;
        }
        found.push_back(r.search.solution.states);
        Add(previous, static_cast<int>(j), std::move(r.search), previous[j].greedy && c == 0,
            &next);
      }
    }
    // A converged answer refused from one configuration may have a safe order from another.
    if (next.empty() && best_effort && best_effort->solution.converged) {
      for (size_t j = 0; j < previous.size(); ++j) {
        if (Plan(previous[j].states, best_effort->solution.states)->status ==
            TransitionStatus::kSafe) {
          Add(previous, static_cast<int>(j), *best_effort, false, &next);
        }
      }
    }
    if (next.empty()) {
      Layer stay = Stay(previous, best_effort.value_or(SearchResult{}));
      // A configuration that converged without a safe transition: the plan says why.
      if (options_.plan_transitions && stay.front().search.solution.converged) {
        for (Node& n : stay) n.transition = Plan(n.states, n.search.solution.states);
      }
      return stay;
    }
    Relax(previous, &next);
    Prune(&next);
    return next;
  }

  void Add(const Layer& previous, int parent, SearchResult search, bool greedy, Layer* next) {
    const std::vector<int>& from = previous[static_cast<size_t>(parent)].states;
    const int cost =
        previous[static_cast<size_t>(parent)].cost + CountSwitches(from, search.solution.states);
    for (Node& n : *next) {
      if (n.states != search.solution.states) continue;
      n.greedy = n.greedy || greedy;
      return;  // Relax finds its cheapest parent
    }
    Node node;
    node.states = search.solution.states;
    node.cost = cost;
    node.parent = parent;
    node.greedy = greedy;
    if (options_.plan_transitions) node.transition = Plan(from, node.states);
    node.search = std::move(search);
    next->push_back(std::move(node));
  }

  // The cheapest parent of every candidate (with a safe transition when planning).
  void Relax(const Layer& previous, Layer* next) {
    for (Node& n : *next) {
      for (size_t j = 0; j < previous.size(); ++j) {
        const int cost = previous[j].cost + CountSwitches(previous[j].states, n.states);
        if (cost >= n.cost) continue;
        if (options_.plan_transitions) {
          std::shared_ptr<const Transition> plan = Plan(previous[j].states, n.states);
          if (plan->status != TransitionStatus::kSafe) continue;
          n.transition = plan;
        }
        n.cost = cost;
        n.parent = static_cast<int>(j);
      }
    }
  }

  // The cheapest `candidates` (ties: the smaller error) and the greedy chain's node.
  void Prune(Layer* next) const {
    std::stable_sort(next->begin(), next->end(), [](const Node& a, const Node& b) {
      return a.cost != b.cost ? a.cost < b.cost : a.search.solution.error < b.search.solution.error;
    });
    const size_t keep = static_cast<size_t>(options_.candidates);
    if (next->size() <= keep) return;
    auto greedy = std::find_if(next->begin(), next->end(), [](const Node& n) { return n.greedy; });
    if (greedy != next->end() && static_cast<size_t>(greedy - next->begin()) >= keep) {
      std::iter_swap(next->begin() + static_cast<std::ptrdiff_t>(keep - 1), greedy);
    }
    next->resize(keep);
  }

  // No candidate converged: the arm stays in every kept configuration.
  static Layer Stay(const Layer& previous, const SearchResult& best_effort) {
    Layer next;
    for (size_t j = 0; j < previous.size(); ++j) {
      Node n;
      n.states = previous[j].states;
      n.cost = previous[j].cost;
      n.parent = static_cast<int>(j);
      n.greedy = previous[j].greedy;
      n.stayed = true;
      n.search = best_effort;
      next.push_back(std::move(n));
    }
    return next;
  }

  static void Backtrack(const std::vector<Layer>& layers, PathResult* result) {
    const Layer& last = layers.back();
    size_t index = 0;
    for (size_t k = 1; k < last.size(); ++k) {
      if (last[k].cost < last[index].cost) index = k;
    }
    result->waypoints.resize(layers.size() - 1);
    for (size_t layer = layers.size() - 1; layer > 0; --layer) {
      const Node& node = layers[layer][index];
      index = static_cast<size_t>(node.parent);
      PathWaypoint& w = result->waypoints[layer - 1];
      w.search = node.search;
      w.previous = layers[layer - 1][index].states;
      if (node.transition) w.transition = *node.transition;
      if (node.stayed) continue;
      w.moved = true;
      ++result->converged;
      result->total_switches += CountSwitches(w.previous, node.states);
    }
  }

  const Searcher& searcher_;
  const ObstacleField* obstacles_;
  const PathOptions& options_;
  std::map<std::pair<std::vector<int>, std::vector<int>>, std::shared_ptr<const Transition>>
      plans_;  // this waypoint's
};

}  // namespace

PathResult SearchPath(const Searcher& searcher, std::span<const Pose2> waypoints,
                      const ObstacleField* obstacles, std::span<const int> start,
                      const PathOptions& options) {
  if (options.candidates < 1) throw std::invalid_argument("path: candidates must be >= 1");
  if (!searcher.solver().manipulator().ValidStates(start)) {
    throw std::invalid_argument("path: the start configuration is not valid for the manipulator");
  }
  return PathSearch(searcher, obstacles, options).Run(waypoints, start);
}

}  // namespace densik
