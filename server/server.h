// densik-server as a library: the configuration, start-up (listen, health NOT_SERVING, build or
// load the densities, SERVING) and graceful shutdown. main.cc parses flags and signals around
// it; the integration tests run it in-process.
#pragma once

#include <chrono>
#include <cstddef>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "densik/arm_model.h"
#include "densik/wire/request_limits.h"
#include "densik/wire/service_name.h"
#include "density_cache.h"
#include "tls.h"

namespace grpc {
class Server;
class ServerCredentials;
}  // namespace grpc
namespace prometheus {
class Exposer;
}  // namespace prometheus

namespace densik::server {

class Engine;
class HealthService;
class InverseKinematicsService;
class RefreshedRegistry;
class ServiceMetrics;

using wire::kServiceName;
using wire::RequestLimits;

struct ServerConfig {
  std::string listen = "127.0.0.1:50051";  ///< HOST:PORT; port 0 picks a free one.
  int threads = 0;                         ///< SolveBatch and density-build threads; 0 = cores.
  /// Density cache and map store folder (maps in `<cache_dir>/maps/`); empty = neither.
  std::string cache_dir;
  size_t map_cache_bytes = size_t{256} << 20;
  /// Bound on the files of the map store; 0 = no map store (maps in memory only).
  size_t map_disk_bytes = size_t{1} << 30;
  int max_message_bytes = 64 << 20;  ///< Largest request or response.
  RequestLimits limits;
  /// Empty = no metrics endpoint. A bare port (or ":PORT", "localhost:PORT") binds 127.0.0.1
  /// only; every other interface needs its address ("0.0.0.0:PORT", "[::]:PORT").
  std::string metrics_listen = "127.0.0.1:9464";
  bool reflection = true;
  TlsConfig tls;  ///< No file: plaintext.
  /// Built-in manipulators to hold: "paper-P" for P in 2..32.
  std::vector<std::string> manipulators = {"paper-17"};
  /// Manipulator description files (docs/MANIPULATORS.md) whose arms are held too, after
  /// the built-in ones.
  std::vector<std::string> manipulator_files;
  /// The default manipulator's name; empty: the first built-in one, else the first file's.
  std::string default_manipulator;
  /// Largest estimated memory of one file's density functions; a file over it is refused
  /// before anything is built.
  size_t max_density_bytes = size_t{1} << 30;
};

/// How one manipulator's densities became resident.
struct DensityOrigin {
  std::string manipulator;
  bool from_cache = false;
  CacheStatus cache_status = CacheStatus::kMissing;  ///< When a cache folder is set.
  std::string cache_detail;
  double seconds = 0.0;  ///< Build or load time.
  size_t bytes = 0;
};

/// Parses a manipulator name ("paper-P"). @throws std::invalid_argument on an unknown name.
Manipulator MakeNamedManipulator(const std::string& name);

/// The arms a configuration names: the built-in ones, then those of the files, the default
/// moved first. @throws io::FileError on a bad file (naming file, line and key) or a name
/// given twice; std::invalid_argument on an unknown built-in name, a name given twice among
/// them, no manipulator at all or an unknown default.
std::vector<ArmModel> ConfiguredArms(const ServerConfig& config);

class Server {
 public:
  /// @throws std::invalid_argument on a bad configuration (e.g. unknown manipulator, a TLS
  ///         file that cannot be used, a malformed metrics address); io::FileError on a bad
  ///         manipulator file (ConfiguredArms).
  explicit Server(ServerConfig config);
  ~Server();
  Server(const Server&) = delete;
  Server& operator=(const Server&) = delete;

  /// Listens, with every service answering (health NOT_SERVING, solves UNAVAILABLE).
  /// @throws std::runtime_error when an address cannot be bound.
  void Start();
  /// Builds or loads the densities of every manipulator, turns health to SERVING, then writes
  /// the cache files of the densities it built (with a cache folder).
  void LoadDensities();
  /// Builds each manipulator's reachability table and attaches it (searches run without one,
  /// slower, until then). Call after LoadDensities; the server keeps serving meanwhile.
  /// Returns the seconds it took. A stop requested on `stop` (at shutdown) cancels the build
  /// within milliseconds: @throws ReachTableCancelled, with the tables built so far attached.
  double BuildReachTables(std::stop_token stop = {});

  /// The bound gRPC port (after Start).
  int port() const { return port_; }
  /// The bound metrics port, or 0 without a metrics endpoint.
  int metrics_port() const;
  const std::vector<DensityOrigin>& density_origins() const { return origins_; }
  /// Calls of densik.v1.InverseKinematics in progress.
  int inflight_calls() const;
  /// SolveStream calls open (their reactors alive).
  int open_streams() const;
  /// The metrics in Prometheus' text format, as the metrics endpoint serves them; also after
  /// Shutdown, when the endpoint is gone.
  std::string MetricsExposition() const;
  const ServerConfig& config() const { return config_; }
  Engine& engine() { return *engine_; }

  /// Graceful shutdown: health NOT_SERVING, no new calls, in-flight calls finish (cancelled
  /// past `drain`), batch workers joined. Idempotent.
  void Shutdown(std::chrono::milliseconds drain);

 private:
  // The gauges and counters that mirror state held elsewhere, refreshed at each collection.
  void AddStateMetrics();
  void StartMetricsEndpoint();

  ServerConfig config_;
  std::vector<ArmModel> arms_;
  std::shared_ptr<RefreshedRegistry> metrics_;
  std::unique_ptr<ServiceMetrics> service_metrics_;
  std::unique_ptr<Engine> engine_;
  std::unique_ptr<HealthService> health_;
  std::unique_ptr<InverseKinematicsService> service_;
  std::shared_ptr<grpc::ServerCredentials> credentials_;
  std::unique_ptr<grpc::Server> grpc_server_;
  std::unique_ptr<prometheus::Exposer> exposer_;
  std::vector<DensityOrigin> origins_;
  int port_ = 0;
  bool shut_down_ = false;
};

}  // namespace densik::server
