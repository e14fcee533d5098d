// Start-up: health NOT_SERVING until the densities are resident, then SERVING; the density
// cache: a round trip gives identical answers, and a bad cache is rebuilt, never used.
#include <openssl/evp.h>

#include <thread>

#include "../common/file_bytes.h"
#include "../common/sanitizers.h"
#include "density_cache.h"
#include "test_support.h"

namespace densik::test {
namespace {

using grpc::health::v1::HealthCheckResponse;

// ASan and TSan slow the density build down several times (19 s measured under ASan + UBSan on
// a loaded 2-core machine against a few seconds in Release); the bound scales with them.
constexpr double kSanitizerSlowdown = densik::sanitizer::Slowdown(6.0);

TEST(StartupTest, HealthFlipsToServingOnceDensitiesAreResident) {
  server::ServerConfig config = TestConfig();
  server::Server s(config);
  s.Start();
  auto channel = Connect(s.port());
  auto health = grpc::health::v1::Health::NewStub(channel);
  auto stub = v1::InverseKinematics::NewStub(channel);

  // Watch from before the load: it must see NOT_SERVING, then SERVING.
  grpc::ClientContext watch_context;
  watch_context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  grpc::health::v1::HealthCheckRequest watch_request;
  watch_request.set_service(server::kServiceName);
  auto watch = health->Watch(&watch_context, watch_request);
  grpc::health::v1::HealthCheckResponse update;
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::NOT_SERVING);

  grpc::Status status;
  EXPECT_EQ(HealthStatus(*health, "", &status), HealthCheckResponse::NOT_SERVING);
  EXPECT_TRUE(status.ok());
  EXPECT_EQ(HealthStatus(*health, server::kServiceName, &status), HealthCheckResponse::NOT_SERVING);
  v1::SolveRequest request;
  request.mutable_target()->set_x(8.0);
  v1::SolveResponse response;
  EXPECT_EQ(stub->Solve(Context().get(), request, &response).error_code(),
            grpc::StatusCode::UNAVAILABLE);
  v1::PingResponse pong;
  EXPECT_TRUE(stub->Ping(Context().get(), {}, &pong).ok());  // the transport is up

  const auto start = std::chrono::steady_clock::now();
  s.LoadDensities();
  const double load_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  // Generous on a shared machine; the bar (2 s) is measured in the demo.
  EXPECT_LT(load_s, 10.0 * kSanitizerSlowdown);
  EXPECT_EQ(HealthStatus(*health, "", &status), HealthCheckResponse::SERVING);
  EXPECT_EQ(HealthStatus(*health, server::kServiceName, &status), HealthCheckResponse::SERVING);
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::SERVING);
  EXPECT_TRUE(stub->Solve(Context().get(), request, &response).ok());

  // At shutdown the watch sees NOT_SERVING and ends cleanly instead of holding the drain up.
  std::thread stopper([&] { s.Shutdown(std::chrono::seconds(10)); });
  ASSERT_TRUE(watch->Read(&update));
  EXPECT_EQ(update.status(), HealthCheckResponse::NOT_SERVING);
  EXPECT_FALSE(watch->Read(&update));
  EXPECT_TRUE(watch->Finish().ok());
  stopper.join();
}

class CacheTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("densik-cache-test-" + std::to_string(::getpid()));
    std::filesystem::remove_all(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  server::ServerConfig Config() const {
    server::ServerConfig config = TestConfig();
    config.cache_dir = dir_.string();
    config.metrics_listen = "";
    return config;
  }
  std::filesystem::path CacheFile() const {
    return server::DensityCachePath(dir_, MakePaperManipulator(17));
  }

  // Answers of a server for a fixed set of targets on the bench map, by SolveBatch.
  static v1::SolveBatchResponse Answers(const server::Server& s) {
    auto stub = v1::InverseKinematics::NewStub(Connect(s.port()));
    v1::SolveBatchRequest batch;
    *batch.mutable_grid() = ToWire(BenchMap(1));
    const std::vector<Pose2> targets = BenchTargets();
    for (size_t k = 0; k < targets.size(); k += 37) *batch.add_targets() = ToWire(targets[k]);
    v1::SolveBatchResponse response;
    EXPECT_TRUE(stub->SolveBatch(Context().get(), batch, &response).ok());
    response.clear_wall_time_us();
    for (auto& r : *response.mutable_results()) r.clear_solve_time_us();
    return response;
  }

  // Recomputes the payload SHA-256 of a cache file (header bytes 56..87), as a forger would.
  static void FixChecksum(std::string* bytes) {
    unsigned int size = 0;
    EVP_Digest(bytes->data() + 96, bytes->size() - 96,
               reinterpret_cast<unsigned char*>(bytes->data() + 56), &size, EVP_sha256(), nullptr);
  }

  std::filesystem::path dir_;
};

TEST_F(CacheTest, RoundTripGivesIdenticalAnswersAndACorruptCacheIsRebuilt) {
  v1::SolveBatchResponse built;
  {
    auto s = StartServer(Config());
    ASSERT_EQ(s->density_origins().size(), 1u);
    EXPECT_FALSE(s->density_origins()[0].from_cache);
    EXPECT_EQ(s->density_origins()[0].cache_status, server::CacheStatus::kMissing);
    built = Answers(*s);
  }
  ASSERT_TRUE(std::filesystem::exists(CacheFile()));
  const std::string pristine = ReadFileBytes(CacheFile());
  {
    auto s = StartServer(Config());
    EXPECT_TRUE(s->density_origins()[0].from_cache);
    EXPECT_EQ(s->density_origins()[0].cache_status, server::CacheStatus::kLoaded);
    EXPECT_TRUE(Answers(*s).SerializeAsString() == built.SerializeAsString());
  }
  // Flip one payload byte: the checksum fails, the server rebuilds and rewrites the file.
  std::string corrupt = pristine;
  corrupt[corrupt.size() / 2] ^= 0x5a;
  WriteFileBytes(CacheFile(), corrupt);
  {
    auto s = StartServer(Config());
    EXPECT_FALSE(s->density_origins()[0].from_cache);
    EXPECT_EQ(s->density_origins()[0].cache_status, server::CacheStatus::kChecksum);
    EXPECT_TRUE(Answers(*s).SerializeAsString() == built.SerializeAsString());
  }
  EXPECT_TRUE(ReadFileBytes(CacheFile()) == pristine);  // rewritten, and the build is deterministic
  {
    auto s = StartServer(Config());
    EXPECT_TRUE(s->density_origins()[0].from_cache);
  }
}

TEST_F(CacheTest, BadFilesAreReportedAndNeverUsed) {
  const Manipulator arm = MakePaperManipulator(17);
  const DensityGridSpec spec;
  server::StoreDensityCache(dir_, arm, SectionDensities::Build(arm, spec));
  const std::string pristine = ReadFileBytes(CacheFile());
  EXPECT_EQ(server::LoadDensityCache(dir_, arm, spec).status, server::CacheStatus::kLoaded);

  auto status_of = [&](const std::string& bytes) {
    WriteFileBytes(CacheFile(), bytes);
    const server::CacheLoadResult r = server::LoadDensityCache(dir_, arm, spec);
    EXPECT_EQ(r.densities.has_value(), r.status == server::CacheStatus::kLoaded);
    return r.status;
  };
  EXPECT_EQ(status_of(pristine.substr(0, pristine.size() - 1)), server::CacheStatus::kTruncated);
  EXPECT_EQ(status_of(pristine.substr(0, 50)), server::CacheStatus::kTruncated);
  EXPECT_EQ(status_of(""), server::CacheStatus::kTruncated);
  EXPECT_EQ(status_of(std::string(4096, 'x')), server::CacheStatus::kBadHeader);
  std::string other_version = pristine;
  other_version[8] = 1;  // the format before the mirrored flag
  EXPECT_EQ(status_of(other_version), server::CacheStatus::kBadHeader);
  std::string checksum = pristine;
  checksum[200] ^= 1;
  EXPECT_EQ(status_of(checksum), server::CacheStatus::kChecksum);
  // A payload that passes its (forged) checksum but not the decoder.
  std::string corrupt = pristine;
  corrupt[96 + 8] = static_cast<char>(0xff);  // size_x of section 0 turns negative
  corrupt[96 + 11] = static_cast<char>(0xff);
  FixChecksum(&corrupt);
  EXPECT_EQ(status_of(corrupt), server::CacheStatus::kCorrupt);
  // A changed value in the last section, checksum forged: caught by the fresh-build canary.
  std::string stale = pristine;
  // The last cell of the last section (the final code is the pad) becomes 2^-31 of the scale,
  // a code that decodes and re-encodes to itself.
  stale[stale.size() - 4] = 0x00;
  stale[stale.size() - 3] = static_cast<char>(0x80);
  FixChecksum(&stale);
  EXPECT_EQ(status_of(stale), server::CacheStatus::kStale);
  // A cache of another manipulator under this one's file name.
  const Manipulator other = MakePaperManipulator(8);
  server::StoreDensityCache(dir_, other, SectionDensities::Build(other, spec));
  std::filesystem::rename(server::DensityCachePath(dir_, other), CacheFile());
  EXPECT_EQ(server::LoadDensityCache(dir_, arm, spec).status, server::CacheStatus::kMismatch);
  std::filesystem::remove(CacheFile());
  EXPECT_EQ(server::LoadDensityCache(dir_, arm, spec).status, server::CacheStatus::kMissing);
}

}  // namespace
}  // namespace densik::test
