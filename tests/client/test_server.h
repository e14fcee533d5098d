// An in-process densik-server on a 127.0.0.1 port for the client tests (server/server.h).
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "engine.h"
#include "server.h"

namespace densik::testing {

class TestServer {
 public:
  /// @param port 0 picks a free port; a given port restarts a server where one was.
  explicit TestServer(int port = 0) : TestServer("127.0.0.1:" + std::to_string(port)) {}
  /// @param listen any address densik-server listens on, e.g. "unix:/tmp/densik.sock".
  explicit TestServer(const std::string& listen) : listen_(listen) {
    server::ServerConfig config;
    config.listen = listen;
    config.metrics_listen.clear();
    config.cache_dir = DENSIK_TEST_CACHE_DIR;
    config.map_disk_bytes = 0;  // maps in memory: each test sees its own first upload
    config.threads = 2;
    server_ = std::make_unique<server::Server>(config);
    server_->Start();
    server_->LoadDensities();
  }
  ~TestServer() { Stop(); }

  int port() const { return server_->port(); }
  /// The address to dial: the Unix socket, or 127.0.0.1 and the port picked.
  std::string address() const {
    return listen_.starts_with("unix:") ? listen_ : "127.0.0.1:" + std::to_string(port());
  }
  /// Maps the server's registry holds.
  size_t maps() { return server_->engine().maps().stats().maps; }
  void Stop() { server_->Shutdown(std::chrono::milliseconds(200)); }

 private:
  std::string listen_;
  std::unique_ptr<server::Server> server_;
};

}  // namespace densik::testing
