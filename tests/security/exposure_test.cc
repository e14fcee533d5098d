// What densik-server exposes besides its API: server reflection (on by default, off with
// --no-reflection) and the metrics endpoint (loopback unless an address says otherwise; none
// with an empty --metrics). Checked on in-process servers and on the densik-server binary, whose
// listening sockets are read from /proc.
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <future>
#include <memory>
#include <string>

#include "../common/server_process.h"
#include "densik/client.h"
#include "listening_sockets.h"
#include "metrics.h"
#include "server.h"

namespace densik {
namespace {

using namespace std::chrono_literals;
using testing::ListeningSocket;
using testing::ListeningSockets;
using testing::ServerProcess;

struct ReflectionAnswer {
  grpc::Status status;
  std::string bytes;  // the serialized ServerReflectionResponse
};

// Asks grpc.reflection.v1alpha.ServerReflection for its list of services, with a generic call
// (the reflection protos are not installed): ServerReflectionRequest{list_services: ""} is
// field 7, length 0.
ReflectionAnswer ListServices(const std::string& address) {
  grpc::GenericStub stub(grpc::CreateChannel(address, grpc::InsecureChannelCredentials()));
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() + 10s);
  const std::string request_bytes("\x3a\x00", 2);
  grpc::Slice slice(request_bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::promise<grpc::Status> done;
  stub.UnaryCall(&context, "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
                 grpc::StubOptions(), &request, &response,
                 [&done](grpc::Status s) { done.set_value(std::move(s)); });
  std::future<grpc::Status> status = done.get_future();
  if (status.wait_for(20s) != std::future_status::ready) {
    context.TryCancel();
  }
  ReflectionAnswer answer{status.get(), ""};
  std::vector<grpc::Slice> slices;
  if (answer.status.ok() && response.Dump(&slices).ok()) {
    for (const grpc::Slice& s : slices) {
      answer.bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
    }
  }
  return answer;
}

server::ServerConfig Config() {
  server::ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.metrics_listen.clear();
  config.cache_dir = DENSIK_TEST_CACHE_DIR;
  config.threads = 2;
  return config;
}

std::string Address(const server::Server& s) { return "127.0.0.1:" + std::to_string(s.port()); }

TEST(ReflectionTest, OnByDefaultOffWhenDisabledInTheSameProcess) {
  {
    server::Server on(Config());
    on.Start();
    const ReflectionAnswer answer = ListServices(Address(on));
    ASSERT_TRUE(answer.status.ok()) << answer.status.error_message();
    EXPECT_NE(answer.bytes.find("densik.v1.InverseKinematics"), std::string::npos);
    EXPECT_NE(answer.bytes.find("grpc.health.v1.Health"), std::string::npos);
  }
  // gRPC's reflection plugin registers itself for every server of a process once its library
  // is loaded; a server configured without reflection must still not serve it.
  server::ServerConfig config = Config();
  config.reflection = false;
  server::Server off(config);
  off.Start();
  const ReflectionAnswer answer = ListServices(Address(off));
  EXPECT_EQ(answer.status.error_code(), grpc::StatusCode::UNIMPLEMENTED)
      << answer.status.error_message();
  EXPECT_TRUE(answer.bytes.empty());
  // The API itself is unaffected.
  Client client(Address(off));
  EXPECT_TRUE(client.Ping(std::chrono::system_clock::now() + 10s).ok());
}

TEST(MetricsAddressTest, BarePortsBindLoopbackAndOtherInterfacesNeedAnAddress) {
  using server::MetricsListenAddress;
  EXPECT_EQ(MetricsListenAddress("9090"), "127.0.0.1:9090");
  EXPECT_EQ(MetricsListenAddress(":9090"), "127.0.0.1:9090");
  EXPECT_EQ(MetricsListenAddress("localhost:9090"), "127.0.0.1:9090");
  EXPECT_EQ(MetricsListenAddress("127.0.0.1:0"), "127.0.0.1:0");
  EXPECT_EQ(MetricsListenAddress("0.0.0.0:9464"), "0.0.0.0:9464");
  EXPECT_EQ(MetricsListenAddress("10.1.2.3:9464"), "10.1.2.3:9464");
  EXPECT_EQ(MetricsListenAddress("[::1]:9464"), "[::1]:9464");
  EXPECT_EQ(MetricsListenAddress("[::]:9464"), "[::]:9464");
  // civetweb would read these as more ports, other interfaces, TLS or redirects: refused.
  for (const char* bad : {"9090,9091", "127.0.0.1:9090,9091", "9090s", "9090r", "+9090",
                          "example.com:9090", "::1:9090", "[::1]", "[nope]:1",
                          "127.0.0.1:", "127.0.0.1:99999", "127.0.0.1:-1", "abc", "1.2.3:80"}) {
    EXPECT_THROW(MetricsListenAddress(bad), std::invalid_argument) << bad;
  }
  try {
    MetricsListenAddress("example.com:9090");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--metrics 'example.com:9090'"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(server::ServerConfig{}.metrics_listen, "127.0.0.1:9464");
}

TEST(MetricsAddressTest, BarePortListensOnLoopbackOnly) {
  server::ServerConfig config = Config();
  config.metrics_listen = "0";  // a bare port: any free one, on loopback
  server::Server s(config);
  s.Start();
  EXPECT_EQ(s.config().metrics_listen, "127.0.0.1:0");
  ASSERT_GT(s.metrics_port(), 0);
  std::vector<ListeningSocket> metrics;
  for (const ListeningSocket& socket : ListeningSockets("self")) {
    if (socket.port == s.metrics_port()) metrics.push_back(socket);
  }
  ASSERT_EQ(metrics.size(), 1u);
  EXPECT_EQ(metrics[0].address, "127.0.0.1");
}

std::filesystem::path LogPath(const std::string& name) {
  return std::filesystem::path(DENSIK_TEST_LOG_DIR) / (name + ".log");
}

// The binary with --no-reflection and an empty --metrics: one listening socket (the gRPC
// port), no reflection.
TEST(ServerBinaryExposureTest, NoReflectionAndNoMetricsListener) {
  std::filesystem::create_directories(DENSIK_TEST_LOG_DIR);
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("no-reflection-no-metrics"), SIGTERM);
  server.SpawnWithArgs({"--listen", "127.0.0.1:0", "--metrics", "", "--no-reflection",
                        "--cache-dir", DENSIK_TEST_CACHE_DIR, "--threads", "2"});
  ASSERT_TRUE(server.WaitServing()) << server.Log();
  const std::vector<ListeningSocket> sockets = ListeningSockets(std::to_string(server.pid()));
  ASSERT_EQ(sockets.size(), 1u) << server.Log();
  EXPECT_EQ(sockets[0].address, "127.0.0.1");
  EXPECT_EQ(sockets[0].port, server.port());
  EXPECT_NE(server.Log().find("metrics off; reflection off"), std::string::npos) << server.Log();
  EXPECT_NE(server.Log().find("plaintext"), std::string::npos) << server.Log();
  EXPECT_EQ(ListServices(server.address()).status.error_code(), grpc::StatusCode::UNIMPLEMENTED);
}

// The binary's defaults but for ports: reflection on, metrics on the loopback for a bare port.
TEST(ServerBinaryExposureTest, ReflectionOnAndMetricsOnLoopbackForABarePort) {
  std::filesystem::create_directories(DENSIK_TEST_LOG_DIR);
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("reflection-metrics"), SIGTERM);
  server.SpawnWithArgs({"--listen", "127.0.0.1:0", "--metrics", "0", "--cache-dir",
                        DENSIK_TEST_CACHE_DIR, "--threads", "2"});
  ASSERT_TRUE(server.WaitServing()) << server.Log();
  const std::vector<ListeningSocket> sockets = ListeningSockets(std::to_string(server.pid()));
  ASSERT_EQ(sockets.size(), 2u) << server.Log();
  for (const ListeningSocket& s : sockets) EXPECT_EQ(s.address, "127.0.0.1") << s.port;
  EXPECT_NE(server.Log().find("metrics http://127.0.0.1:0/metrics"), std::string::npos)
      << server.Log();
  const ReflectionAnswer answer = ListServices(server.address());
  ASSERT_TRUE(answer.status.ok()) << answer.status.error_message();
  EXPECT_NE(answer.bytes.find("densik.v1.InverseKinematics"), std::string::npos);
}

TEST(ServerBinaryExposureTest, MalformedMetricsAddressIsAStartUpError) {
  std::filesystem::create_directories(DENSIK_TEST_LOG_DIR);
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("bad-metrics"), SIGTERM);
  server.SpawnWithArgs({"--listen", "127.0.0.1:0", "--metrics", "9090,9091"});
  EXPECT_EQ(server.WaitExit(), 1) << server.Log();
  EXPECT_NE(server.Log().find("--metrics '9090,9091'"), std::string::npos) << server.Log();
}

}  // namespace
}  // namespace densik
