// Helpers of the tests that run the densik-server binary as a child process: free local ports,
// the Prometheus endpoint read over HTTP, and ServerProcess (spawn, wait for SERVING, signal,
// restart on the same port, or run with exactly the flags a test gives and wait for its exit).
// Used by the reliability, replicas and security suites. Header-only; the child is only ever
// signalled by its own pid.
#pragma once

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "densik/client.h"
#include "metrics_text.h"

extern char** environ;

namespace densik::testing {

/// Distinct free ports on 127.0.0.1: all sockets are bound at once (so the ports differ), then
/// closed for the servers to take. A port taken by someone else in between makes that server
/// fail to start, and ServerProcess::Start picks new ones.
inline std::vector<int> FreePorts(int count) {
  std::vector<int> sockets, ports;
  for (int i = 0; i < count; ++i) {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    address.sin_port = 0;
    socklen_t length = sizeof(address);
    if (fd < 0 || ::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) != 0 ||
        ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) != 0) {
      throw std::runtime_error(std::string("cannot pick a free port: ") + std::strerror(errno));
    }
    sockets.push_back(fd);
    ports.push_back(ntohs(address.sin_port));
  }
  for (int fd : sockets) ::close(fd);
  return ports;
}

/// GET http://127.0.0.1:port/metrics (HTTP/1.0, the whole answer; bounded by a 2 s timeout).
inline std::string HttpGetMetrics(int port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return "";
  timeval timeout{.tv_sec = 2, .tv_usec = 0};
  ::setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof(timeout));
  ::setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &timeout, sizeof(timeout));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = htons(static_cast<uint16_t>(port));
  std::string answer;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
    const std::string request = "GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n";
    if (::send(fd, request.data(), request.size(), MSG_NOSIGNAL) ==
        static_cast<ssize_t>(request.size())) {
      char buffer[16384];
      ssize_t n = 0;
      while ((n = ::recv(fd, buffer, sizeof(buffer), 0)) > 0) answer.append(buffer, n);
    }
  }
  ::close(fd);
  return answer;
}

/// One densik-server process, its stdout and stderr in a log file (appended to across restarts).
/// Either Start/Spawn run it on 127.0.0.1 with its metrics on another local port (free ports
/// picked here, SERVING seen by a health probe), or SpawnWithArgs runs it with exactly the flags
/// a test gives (e.g. TLS, --listen 127.0.0.1:0; the port is read from its SERVING log line).
class ServerProcess {
 public:
  using Clock = std::chrono::steady_clock;

  /// `stop_signal`: what the destructor stops a server still running with (SIGKILL, or
  /// SIGTERM to let it drain and exit; bounded either way).
  ServerProcess(std::string binary, std::filesystem::path log_path, int stop_signal = SIGKILL)
      : binary_(std::move(binary)), log_path_(std::move(log_path)), stop_signal_(stop_signal) {
    std::filesystem::create_directories(log_path_.parent_path());
    std::ofstream(log_path_, std::ios::trunc);
  }
  ~ServerProcess() { Stop(stop_signal_); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// Starts the server with `args` (besides --listen and --metrics) and waits until it is
  /// SERVING (bounded). With `port` 0 it takes fresh free ports and retries with others when the
  /// server exits early (a port taken in between); a given port (a restart where a server was)
  /// is kept. @throws std::runtime_error when it does not become SERVING.
  void Start(const std::vector<std::string>& args, int port = 0,
             std::chrono::seconds bound = std::chrono::seconds(120)) {
    for (int attempt = 0; attempt < 3; ++attempt) {
      Spawn(args, port);
      if (WaitServing(bound)) return;
      Stop(SIGKILL);
    }
    throw std::runtime_error("densik-server did not become SERVING; see " + log_path_.string());
  }

  /// Starts the server and returns at once. `port` as in Start.
  void Spawn(const std::vector<std::string>& args, int port = 0) {
    Stop(SIGKILL);
    const std::vector<int> ports = FreePorts(2);
    std::vector<std::string> all = {"--listen",
                                    "127.0.0.1:" + std::to_string(port != 0 ? port : ports[0]),
                                    "--metrics", "127.0.0.1:" + std::to_string(ports[1])};
    all.insert(all.end(), args.begin(), args.end());
    SpawnWithArgs(all);
    port_ = port != 0 ? port : ports[0];
    metrics_port_ = ports[1];
  }

  /// Starts the server with exactly `args` (after the binary) and returns at once. port() is
  /// known once WaitServing has read it from the log; metrics_port() stays 0.
  void SpawnWithArgs(const std::vector<std::string>& args) {
    Stop(SIGKILL);
    port_ = 0;
    metrics_port_ = 0;
    std::error_code error;
    const auto size = std::filesystem::file_size(log_path_, error);
    log_offset_ = error ? 0 : static_cast<size_t>(size);
    std::vector<std::string> all = {binary_};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_path_.c_str(),
                                     O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    const int spawned = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) {
      pid_ = -1;
      throw std::runtime_error(std::string("cannot start densik-server: ") +
                               std::strerror(spawned));
    }
  }

  /// Waits until the server is SERVING (true), exits or `bound` passes (false). Polls health
  /// when the port is known (Start, Spawn), else reads the port from the "SERVING on port N"
  /// line this run logs (SpawnWithArgs: the server may speak TLS).
  bool WaitServing(std::chrono::seconds bound = std::chrono::seconds(120)) {
    using namespace std::chrono_literals;
    const auto give_up = Clock::now() + bound;
    if (port_ == 0) {
      static const std::regex kServing("SERVING on port ([0-9]+)");
      while (Clock::now() < give_up) {
        const std::string log = Log();
        const std::string run = log.substr(std::min(log_offset_, log.size()));
        std::smatch m;
        if (std::regex_search(run, m, kServing)) {
          port_ = std::stoi(m[1]);
          return true;
        }
        if (Reaped()) return false;
        std::this_thread::sleep_for(20ms);
      }
      return false;
    }
    densik::Client probe(address());
    while (Clock::now() < give_up && running()) {
      if (probe.Health(kInverseKinematicsService, std::chrono::system_clock::now() + 500ms)
              .serving) {
        return true;
      }
      if (Reaped()) return false;
      std::this_thread::sleep_for(20ms);
    }
    return false;
  }

  /// Waits (bounded) for the server to exit by itself. @return its exit code, or -1 when it is
  /// still running or was killed by a signal.
  int WaitExit(std::chrono::seconds bound = std::chrono::seconds(30)) {
    const auto give_up = Clock::now() + bound;
    while (running() && !Reaped() && Clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (running()) return -1;
    return WIFEXITED(exit_status_) ? WEXITSTATUS(exit_status_) : -1;
  }

  /// Sends `signal` to the child and reaps it (bounded: SIGKILL after 20 s). @return its wait
  /// status (that of the last exit when it is not running).
  int Stop(int signal) {
    if (pid_ <= 0) return exit_status_;
    ::kill(pid_, signal);
    const auto give_up = Clock::now() + std::chrono::seconds(20);
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (Clock::now() > give_up) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    pid_ = -1;
    exit_status_ = status;
    return status;
  }

  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  int port() const { return port_; }
  int metrics_port() const { return metrics_port_; }
  pid_t pid() const { return pid_; }
  bool running() const { return pid_ > 0; }
  std::string Metrics() const { return HttpGetMetrics(metrics_port_); }
  std::string Log() const {
    std::ifstream in(log_path_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  // Reaps the child if it has exited (recording its wait status). @return whether it is gone.
  bool Reaped() {
    int status = 0;
    if (pid_ <= 0) return true;
    if (::waitpid(pid_, &status, WNOHANG) != pid_) return false;
    pid_ = -1;
    exit_status_ = status;
    return true;
  }

  std::string binary_;
  std::filesystem::path log_path_;
  int stop_signal_ = SIGKILL;
  size_t log_offset_ = 0;  // where this run's output begins in the log
  pid_t pid_ = -1;
  int port_ = 0;
  int metrics_port_ = 0;
  int exit_status_ = 0;
};

}  // namespace densik::testing
