// The TCP sockets a process listens on, read from /proc (the security tests' check of what
// densik-server exposes).
#pragma once

#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include "../common/tcp_sockets.h"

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
  ForEachTcpSocket([&](const TcpSocketRow& row) {
    if (row.state != "0A" || !inodes.contains(row.inode)) return;  // 0A: LISTEN
    std::string hex = row.local_hex;
    // An IPv4 address on an IPv6 socket (gRPC's listeners): ::ffff:A.B.C.D.
    if (hex.size() == 32 && hex.starts_with("0000000000000000FFFF0000")) hex = hex.substr(24);
    ListeningSocket s;
    s.port = row.local_port;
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
  });
  return sockets;
}

}  // namespace densik::testing
