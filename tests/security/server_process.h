// A densik-server process (the built binary, with its real flags) for the security tests, and
// the TCP sockets a process listens on, read from /proc.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace densik::testing {

/// One listening TCP socket.
struct ListeningSocket {
  std::string address;  // "127.0.0.1", "0.0.0.0", "::1", "::", or the raw hex of other v6
  int port = 0;
};

/// The TCP sockets in LISTEN state that process `pid` ("self" for this one) holds.
inline std::vector<ListeningSocket> ListeningSockets(const std::string& pid) {
  std::set<std::string> inodes;
  for (const auto& fd : std::filesystem::directory_iterator("/proc/" + pid + "/fd")) {
    std::error_code error;
    const std::string target = std::filesystem::read_symlink(fd.path(), error).string();
    if (!error && target.starts_with("socket:["))
      inodes.insert(target.substr(8, target.size() - 9));
  }
  std::vector<ListeningSocket> sockets;
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, state, queues, timer, retransmits, uid, timeout, inode;
      fields >> slot >> local >> remote >> state >> queues >> timer >> retransmits >> uid >>
          timeout >> inode;
      if (state != "0A" || !inodes.contains(inode)) continue;  // 0A: LISTEN
      const size_t colon = local.find(':');
      std::string hex = local.substr(0, colon);
      // An IPv4 address on an IPv6 socket (gRPC's listeners): ::ffff:A.B.C.D.
      if (hex.size() == 32 && hex.starts_with("0000000000000000FFFF0000")) hex = hex.substr(24);
      ListeningSocket s;
      s.port = std::stoi(local.substr(colon + 1), nullptr, 16);
      if (hex == "0100007F") {
        s.address = "127.0.0.1";
      } else if (hex == "00000000") {
        s.address = "0.0.0.0";
      } else if (hex == "00000000000000000000000001000000") {
        s.address = "::1";
      } else if (hex == "00000000000000000000000000000000") {
        s.address = "::";
      } else {
        s.address = hex;
      }
      sockets.push_back(s);
    }
  }
  return sockets;
}

/// densik-server started with `args` (after the binary), its output in a log file. The
/// destructor stops it (SIGTERM, then SIGKILL after 20 s).
class ServerProcess {
 public:
  ServerProcess(const std::vector<std::string>& args, const std::filesystem::path& log)
      : log_(log) {
    std::vector<std::string> all = {DENSIK_SERVER_BINARY};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, log_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
    const int spawned = posix_spawn(&pid_, argv[0], &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    if (spawned != 0) throw std::runtime_error("cannot start densik-server");
  }
  ~ServerProcess() { Stop(); }
  ServerProcess(const ServerProcess&) = delete;
  ServerProcess& operator=(const ServerProcess&) = delete;

  /// Waits (bounded) for the SERVING line. @return whether it came before the process exited.
  bool WaitServing(std::chrono::seconds bound = std::chrono::seconds(120)) {
    const auto give_up = std::chrono::steady_clock::now() + bound;
    while (std::chrono::steady_clock::now() < give_up) {
      const std::string log = Log();
      std::smatch m;
      static const std::regex kServing("SERVING on port ([0-9]+)");
      if (std::regex_search(log, m, kServing)) {
        port_ = std::stoi(m[1]);
        return true;
      }
      if (Reaped()) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return false;
  }

  /// Waits (bounded) for the process to exit by itself. @return its exit code, or -1 when it
  /// is still running or was killed by a signal.
  int WaitExit(std::chrono::seconds bound = std::chrono::seconds(30)) {
    const auto give_up = std::chrono::steady_clock::now() + bound;
    while (pid_ > 0 && !Reaped() && std::chrono::steady_clock::now() < give_up) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return pid_ > 0 ? -1 : exit_code_;
  }

  /// SIGTERM and reap (bounded). Idempotent.
  void Stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    int status = 0;
    while (::waitpid(pid_, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > give_up) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    pid_ = -1;
  }

  bool Reaped() {
    int status = 0;
    if (pid_ <= 0 || ::waitpid(pid_, &status, WNOHANG) != pid_) return pid_ <= 0;
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    pid_ = -1;
    return true;
  }

  pid_t pid() const { return pid_; }
  int port() const { return port_; }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  std::string Log() const {
    std::ifstream in(log_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  std::filesystem::path log_;
  pid_t pid_ = -1;
  int port_ = 0;
  int exit_code_ = -1;
};

}  // namespace densik::testing
