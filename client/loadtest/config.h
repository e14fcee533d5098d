// densik-loadtest's flags, as parsed.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace densik::loadtest {

struct Config {
  std::string server = "127.0.0.1:50051";
  std::string method = "solve";
  int concurrency = 1;
  int connections = 1;
  int64_t requests = 0;
  double duration_s = 0;
  double rate = 0;
  std::string map_file;
  std::string map_inline_file;
  bool unknown_free = false;  ///< Unknown cells of the map file are free.
  int circles = -1;
  uint64_t seed = 1000;
  std::string targets_file;
  int64_t warmup = 100;
  std::string json_file;
  std::string svg_file;
  bool compare_ping = false;
  bool compare_recovery = false;
  int batch_size = 1000;
  std::string avoidance = "ABC";
  std::string preset = "fast";
  double timeout_s = 10;
  double time_limit_s = 600;
  int64_t max_requests = 50'000'000;
  int bins = 20;
  int rounds = 10;
  bool quiet = false;
  /// --current: the arm's present states, sent as current_states (with --paths: where every
  /// path starts).
  std::vector<int> current;
  std::string objective = "unspecified";  ///< "unspecified" or "fewest-switches"
  /// --paths: waypoints CSV path,step,x,y,theta, played in order over SolveStream.
  std::string paths_file;
  int64_t max_paths = 0;  ///< 0: every path of the file.
  /// --follow: the server follows the arm (SolveRequest.follow); without it the load tester
  /// sends the present states in every request itself.
  bool follow = false;
};

}  // namespace densik::loadtest
