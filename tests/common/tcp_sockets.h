// This machine's TCP sockets as the kernel lists them in /proc/net/tcp and tcp6. gRPC opens
// dual-stack sockets, so its IPv4 connections and listeners are in tcp6 (as ::ffff:A.B.C.D).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace densik::testing {

/// One row of the tables: addresses as the kernel's hex ("0100007F", 32 digits for IPv6), ports
/// as numbers, the state as its two hex digits ("01" ESTABLISHED, "0A" LISTEN).
struct TcpSocketRow {
  std::string local_hex;
  int local_port = 0;
  std::string remote_hex;
  int remote_port = 0;
  std::string state;
  std::string inode;
};

/// Calls `visit(const TcpSocketRow&)` for every row of /proc/net/tcp and /proc/net/tcp6.
template <typename Visit>
void ForEachTcpSocket(Visit visit) {
  const auto split = [](const std::string& address, std::string* hex, int* port) {
    const size_t colon = address.find(':');
    if (colon == std::string::npos) return false;
    *hex = address.substr(0, colon);
    *port = std::stoi(address.substr(colon + 1), nullptr, 16);
    return true;
  };
  for (const char* table : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string slot, local, remote, queues, timer, retransmits, uid, timeout;
      TcpSocketRow row;
      fields >> slot >> local >> remote >> row.state >> queues >> timer >> retransmits >> uid >>
          timeout >> row.inode;
      if (!fields || !split(local, &row.local_hex, &row.local_port) ||
          !split(remote, &row.remote_hex, &row.remote_port)) {
        continue;
      }
      visit(row);
    }
  }
}

/// Established connections whose local port is `local_port` (-1: any) and whose remote port is
/// `remote_port` (-1: any). A server's accepted connections have its port as local port; a
/// client's, as remote port.
inline int EstablishedTcpConnections(int local_port, int remote_port) {
  int count = 0;
  ForEachTcpSocket([&](const TcpSocketRow& row) {
    if (row.state != "01") return;  // ESTABLISHED
    if (local_port >= 0 && row.local_port != local_port) return;
    if (remote_port >= 0 && row.remote_port != remote_port) return;
    ++count;
  });
  return count;
}

}  // namespace densik::testing
