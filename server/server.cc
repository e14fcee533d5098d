#include "server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/impl/server_builder_option.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <thread>

#include "densik/io/manipulator_file.h"
#include "engine.h"
#include "health.h"
#include "metrics.h"
#include "service.h"

namespace densik::server {

namespace {

// Server reflection for this server alone. Loading gRPC's reflection library registers its
// plugin for every ServerBuilder of the process (a static initializer), which would serve
// reflection even with `reflection` off; this option removes that plugin, and adds one of
// its own when reflection is on.
class ReflectionOption : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionOption(bool enabled) : enabled_(enabled) {}
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    const std::string name = grpc::reflection::ProtoServerReflectionPlugin().name();
    std::erase_if(*plugins, [&](const auto& plugin) { return plugin->name() == name; });
    if (enabled_)
      plugins->push_back(std::make_unique<grpc::reflection::ProtoServerReflectionPlugin>());
  }

 private:
  bool enabled_;
};

int ResolveThreads(int threads) {
  if (threads > 0) return threads;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace

Manipulator MakeNamedManipulator(const std::string& name) {
  constexpr std::string_view kPrefix = "paper-";
  if (name.starts_with(kPrefix)) {
    int modules = 0;
    const char* begin = name.data() + kPrefix.size();
    const char* end = name.data() + name.size();
    auto [ptr, ec] = std::from_chars(begin, end, modules);
    if (ec == std::errc() && ptr == end && modules >= 2 && modules <= 32) {
      return MakePaperManipulator(modules);
    }
  }
  throw std::invalid_argument("unknown manipulator '" + name +
                              "' (known: paper-P for P modules, 2 <= P <= 32)");
}

namespace {

// The arms of the files, read whole and checked against each other and the built-in names.
std::vector<io::ManipulatorFile> ReadManipulatorFiles(const ServerConfig& config) {
  io::ManipulatorFileLimits limits;
  limits.max_density_bytes = config.max_density_bytes;
  std::vector<io::ManipulatorFile> files;
  for (const std::string& path : config.manipulator_files) {
    files.push_back(io::ReadManipulatorFile(path, limits));
  }
  io::CheckDistinctNames(files);
  for (const io::ManipulatorFile& file : files) {
    const std::string& name = file.arm.manipulator.name();
    if (std::find(config.manipulators.begin(), config.manipulators.end(), name) !=
        config.manipulators.end()) {
      throw io::FileError(file.name_location, "name",
                          "'" + name + "' is also a built-in manipulator (--manipulators)");
    }
  }
  return files;
}

}  // namespace

std::vector<ArmModel> ConfiguredArms(const ServerConfig& config) {
  std::vector<ArmModel> arms;
  for (const std::string& name : config.manipulators) {
    if (std::any_of(arms.begin(), arms.end(),
                    [&](const ArmModel& a) { return a.manipulator.name() == name; })) {
      throw std::invalid_argument("manipulator '" + name + "' named twice (--manipulators)");
    }
    arms.push_back(MakeArmModel(MakeNamedManipulator(name)));
  }
  for (io::ManipulatorFile& file : ReadManipulatorFiles(config)) {
    arms.push_back(std::move(file.arm));
  }
  if (arms.empty()) throw std::invalid_argument("no manipulator configured");
  if (!config.default_manipulator.empty()) {
    auto it = std::find_if(arms.begin(), arms.end(), [&](const ArmModel& a) {
      return a.manipulator.name() == config.default_manipulator;
    });
    if (it == arms.end()) {
      throw std::invalid_argument("--default-manipulator: no manipulator named '" +
                                  config.default_manipulator + "' is configured");
    }
    std::rotate(arms.begin(), it, it + 1);  // the default first, the others in order
  }
  return arms;
}

namespace {

// The map store of a configuration with a cache folder; a folder that cannot be used leaves
// the server with maps in memory only (logged), as a density cache that cannot be written does.
std::unique_ptr<MapStore> OpenMapStore(const ServerConfig& config) {
  if (config.cache_dir.empty() || config.map_disk_bytes == 0) return nullptr;
  const std::filesystem::path dir = std::filesystem::path(config.cache_dir) / "maps";
  try {
    return std::make_unique<MapStore>(dir, config.map_disk_bytes);
  } catch (const std::exception& e) {
    spdlog::warn("map store {} not used: {}; registered maps are kept in memory only", dir.string(),
                 e.what());
    return nullptr;
  }
}

}  // namespace

Server::Server(ServerConfig config) : config_(std::move(config)) {
  arms_ = ConfiguredArms(config_);
  // Grids are checked padded for the widest sectors of any arm.
  SectorSpec& widest = config_.limits.widest_sectors;
  widest = SectorSpec{0.0, 0.0};
  for (const ArmModel& arm : arms_) {
    widest.b_arm = std::max(widest.b_arm, arm.settings.sectors.b_arm);
    widest.c_arm = std::max(widest.c_arm, arm.settings.sectors.c_arm);
  }
  config_.threads = ResolveThreads(config_.threads);
  if (!config_.metrics_listen.empty()) {
    config_.metrics_listen = MetricsListenAddress(config_.metrics_listen);
  }
  credentials_ = MakeServerCredentials(config_.tls);  // checks the TLS files before anything
  metrics_ = std::make_shared<RefreshedRegistry>();
  service_metrics_ = std::make_unique<ServiceMetrics>(metrics_->registry());
  engine_ = std::make_unique<Engine>(config_.limits, config_.map_cache_bytes, config_.threads,
                                     metrics_->registry(), OpenMapStore(config_));
  health_ = std::make_unique<HealthService>(std::vector<std::string>{kServiceName});
  service_ = std::make_unique<InverseKinematicsService>(*engine_, *service_metrics_);
  AddStateMetrics();
}

namespace {

prometheus::Gauge& AddGauge(prometheus::Registry& registry, const std::string& name,
                            const std::string& help) {
  return prometheus::BuildGauge().Name(name).Help(help).Register(registry).Add({});
}

}  // namespace

void Server::AddStateMetrics() {
  prometheus::Registry& registry = metrics_->registry();
  prometheus::BuildGauge()
      .Name("densik_build_info")
      .Help("densik, gRPC and protobuf versions (value 1)")
      .Register(registry)
      .Add({{"version", DENSIK_VERSION},
            {"grpc", grpc::Version()},
            {"protobuf", google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION)}})
      .Set(1);
  prometheus::Gauge& serving =
      AddGauge(registry, "densik_serving", "1 once the densities are resident");
  prometheus::Family<prometheus::Gauge>& density_bytes =
      prometheus::BuildGauge()
          .Name("densik_density_bytes")
          .Help("Memory held by the density functions")
          .Register(registry);
  prometheus::Gauge& maps = AddGauge(registry, "densik_maps_cached", "Obstacle maps held");
  prometheus::Gauge& map_bytes =
      AddGauge(registry, "densik_map_cache_bytes", "Bytes held by obstacle maps and their fields");
  prometheus::Gauge& map_capacity =
      AddGauge(registry, "densik_map_cache_capacity_bytes", "Bound of the map cache");
  prometheus::Counter& evictions = prometheus::BuildCounter()
                                       .Name("densik_map_cache_evictions_total")
                                       .Help("Maps evicted from the map cache")
                                       .Register(registry)
                                       .Add({});
  prometheus::Gauge& stored_maps =
      AddGauge(registry, "densik_map_store_files", "Map files in the map store (--cache-dir)");
  prometheus::Gauge& stored_bytes =
      AddGauge(registry, "densik_map_store_bytes", "Bytes of the map store's files");
  prometheus::Gauge& store_capacity = AddGauge(registry, "densik_map_store_capacity_bytes",
                                               "Bound of the map store (0: no map store)");
  prometheus::Counter& refused =
      prometheus::BuildCounter()
          .Name("densik_map_store_refused_total")
          .Help("Map files refused (not hashing to their name) and removed")
          .Register(registry)
          .Add({});
  prometheus::Gauge& inflight =
      AddGauge(registry, "densik_inflight_calls", "Calls in progress (a stream counts once)");
  prometheus::Gauge& streams = AddGauge(registry, "densik_streams_open", "SolveStream calls open");
  metrics_->AddRefresh([this, &inflight, &serving, &density_bytes, &maps, &map_bytes, &map_capacity,
                        &evictions, &streams, &stored_maps, &stored_bytes, &store_capacity,
                        &refused] {
    inflight.Set(service_metrics_->inflight());
    streams.Set(service_->open_streams());
    const MapRegistry::Stats stats = engine_->maps().stats();
    maps.Set(static_cast<double>(stats.maps));
    map_bytes.Set(static_cast<double>(stats.bytes));
    map_capacity.Set(static_cast<double>(stats.capacity_bytes));
    // Mirrors the registry's count (refreshes run one at a time).
    evictions.Increment(static_cast<double>(stats.evictions) - evictions.Value());
    if (const MapStore* store = engine_->map_store(); store != nullptr) {
      const MapStore::Stats disk = store->stats();
      stored_maps.Set(static_cast<double>(disk.files));
      stored_bytes.Set(static_cast<double>(disk.bytes));
      store_capacity.Set(static_cast<double>(disk.capacity_bytes));
      refused.Increment(static_cast<double>(disk.refused) - refused.Value());
    }
    const Catalog* catalog = engine_->catalog();
    serving.Set(catalog != nullptr ? 1.0 : 0.0);
    if (catalog == nullptr) return;
    for (const auto& m : catalog->manipulators()) {
      density_bytes.Add({{"manipulator", m->manipulator.name()}})
          .Set(static_cast<double>(m->densities.memory_bytes()));
    }
  });
}

Server::~Server() { Shutdown(std::chrono::milliseconds(0)); }

void Server::Start() {
  grpc::ServerBuilder builder;
  // gRPC sets SO_REUSEPORT by default: a second server on a busy port would bind it too and
  // silently share its connections (tests running in parallel saw another server's TLS
  // certificate). One port, one server: a busy port fails the start instead.
  builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
  builder.SetOption(std::make_unique<ReflectionOption>(config_.reflection));
  builder.AddListeningPort(config_.listen, credentials_, &port_);
  builder.SetMaxReceiveMessageSize(config_.max_message_bytes);
  builder.SetMaxSendMessageSize(config_.max_message_bytes);
  builder.RegisterService(service_.get());
  builder.RegisterService(health_.get());
  grpc_server_ = builder.BuildAndStart();
  if (grpc_server_ == nullptr || port_ == 0) {
    grpc_server_.reset();
    throw std::runtime_error("cannot listen on " + config_.listen);
  }
  if (!config_.metrics_listen.empty()) StartMetricsEndpoint();
}

void Server::StartMetricsEndpoint() {
  try {
    exposer_ = std::make_unique<prometheus::Exposer>(config_.metrics_listen, 2);
  } catch (const std::exception& e) {
    throw std::runtime_error("metrics: cannot listen on " + config_.metrics_listen + ": " +
                             e.what());
  }
  exposer_->RegisterCollectable(metrics_);
}

int Server::inflight_calls() const { return service_metrics_->inflight(); }

std::string Server::MetricsExposition() const { return TextExposition(*metrics_); }

int Server::open_streams() const { return service_->open_streams(); }

int Server::metrics_port() const {
  if (!exposer_) return 0;
  const std::vector<int> ports = exposer_->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

void Server::LoadDensities() {
  auto catalog = std::make_unique<Catalog>();
  const DensityBuildOptions build{.threads = config_.threads};
  for (const ArmModel& arm : arms_) {
    const Manipulator& manipulator = arm.manipulator;
    const DensityGridSpec& spec = arm.settings.density;
    DensityOrigin origin;
    origin.manipulator = manipulator.name();
    const auto start = std::chrono::steady_clock::now();
    std::optional<SectionDensities> densities;
    if (!config_.cache_dir.empty()) {
      CacheLoadResult cached = LoadDensityCache(config_.cache_dir, manipulator, spec);
      origin.cache_status = cached.status;
      origin.cache_detail = cached.detail;
      if (cached.status == CacheStatus::kLoaded) {
        densities = std::move(cached.densities);
        origin.from_cache = true;
      } else if (cached.status == CacheStatus::kMissing) {
        spdlog::info("density cache for {}: none yet ({}); building", manipulator.name(),
                     cached.detail);
      } else {
        spdlog::warn("density cache for {} not used: {} ({}); rebuilding", manipulator.name(),
                     CacheStatusName(cached.status), cached.detail);
      }
    }
    if (!densities) densities = SectionDensities::Build(manipulator, spec, build);
    origin.seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    origin.bytes = densities->memory_bytes();
    origins_.push_back(origin);
    catalog->Add(std::make_unique<LoadedManipulator>(arm, std::move(*densities)));
  }
  const Catalog* published = catalog.get();
  engine_->Publish(std::move(catalog));
  health_->SetServing(true);
  // Caches are written once the server is SERVING, so that writing (and fsync) never delays
  // start-up; a failure only costs the next start a rebuild.
  if (config_.cache_dir.empty()) return;
  for (size_t k = 0; k < origins_.size(); ++k) {
    if (origins_[k].from_cache) continue;
    const LoadedManipulator& m = *published->manipulators()[k];
    try {
      StoreDensityCache(config_.cache_dir, m.manipulator, m.densities);
      spdlog::info("density cache for {} written to {}", m.manipulator.name(),
                   DensityCachePath(config_.cache_dir, m.manipulator).string());
    } catch (const std::exception& e) {
      spdlog::warn("density cache for {} not written: {}", m.manipulator.name(), e.what());
    }
  }
}

namespace {

// The reachability table's defaults scaled with the arm, like its other settings, so that the
// searches can use the table at the arm's tolerance and L^2.
ReachTableOptions ReachOptionsFor(const LoadedManipulator& m) {
  const double scale = LengthScale(m.manipulator);
  ReachTableOptions options;
  options.cell_size *= scale;
  options.tolerance = std::max(options.tolerance * scale, m.settings.tolerance);
  options.length_scale_squared = m.settings.length_scale_squared;
  return options;
}

}  // namespace

double Server::BuildReachTables(std::stop_token stop) {
  const auto start = std::chrono::steady_clock::now();
  const Catalog* catalog = engine_->catalog();
  if (catalog == nullptr) throw std::logic_error("server: BuildReachTables before LoadDensities");
  for (const auto& m : catalog->manipulators()) {
    const auto one = std::chrono::steady_clock::now();
    ReachTable table = ReachTable::Build(m->manipulator, ReachOptionsFor(*m), stop);
    const size_t bytes = table.memory_bytes();
    m->AttachReachTable(std::move(table));
    spdlog::info("reachability table for {} ready: {:.1f} MiB in {:.3f} s", m->manipulator.name(),
                 static_cast<double>(bytes) / (1 << 20),
                 std::chrono::duration<double>(std::chrono::steady_clock::now() - one).count());
  }
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

void Server::Shutdown(std::chrono::milliseconds drain) {
  if (shut_down_) return;
  shut_down_ = true;
  health_->Shutdown();
  if (grpc_server_) {
    // Refuse new calls, let those in flight finish within the deadline (bounded polling),
    // then stop gRPC, cancelling whatever is left.
    service_->StartDraining();
    const auto deadline = std::chrono::steady_clock::now() + drain;
    while ((service_metrics_->inflight() > 0 || health_->active_watches() > 0) &&
           std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    // A short grace for calls that arrive in between, refused with UNAVAILABLE rather than
    // cancelled, and for unary answers handed to gRPC but not yet sent (a unary call stops
    // counting when its answer is handed over). At least 10 ms of it even when the drain's
    // deadline has passed, unless there was no drain. Idle connections hold gRPC's shutdown up
    // for this long at most.
    using Duration = std::chrono::steady_clock::duration;
    const Duration grace =
        drain.count() > 0
            ? std::clamp<Duration>(deadline - std::chrono::steady_clock::now(),
                                   std::chrono::milliseconds(10), std::chrono::milliseconds(200))
            : Duration(0);
    grpc_server_->Shutdown(std::chrono::system_clock::now() + grace);
    grpc_server_->Wait();
  }
  engine_->Stop();
  exposer_.reset();
}

}  // namespace densik::server
