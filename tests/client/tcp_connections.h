// Counts this machine's established TCP connections from /proc/net/tcp and tcp6, so that a test
// can see how many connections a client opened to a local server. gRPC opens dual-stack
// sockets, so connections to 127.0.0.1 are listed in tcp6 (as ::ffff:127.0.0.1).
#pragma once

#include <fstream>
#include <sstream>
#include <string>

namespace densik::testing {

// Established connections whose local port is `local_port` (-1: any) and whose remote port is
// `remote_port` (-1: any). A server's accepted connections have its port as local port; a
// client's, as remote port.
inline int EstablishedTcpConnections(int local_port, int remote_port) {
  int count = 0;
  for (const char* path : {"/proc/net/tcp", "/proc/net/tcp6"}) {
    std::ifstream table(path);
    std::string line;
    std::getline(table, line);  // the header
    while (std::getline(table, line)) {
      // "  sl  local_address rem_address   st ...", addresses as hex "0100007F:1F90" (IPv6: 32
      // hex digits before the colon).
      std::istringstream fields(line);
      std::string slot, local, remote, state;
      if (!(fields >> slot >> local >> remote >> state)) continue;
      const auto port_of = [](const std::string& address) {
        const size_t colon = address.find(':');
        return colon == std::string::npos ? -2 : std::stoi(address.substr(colon + 1), nullptr, 16);
      };
      if (state != "01") continue;  // TCP_ESTABLISHED
      if (local_port >= 0 && port_of(local) != local_port) continue;
      if (remote_port >= 0 && port_of(remote) != remote_port) continue;
      ++count;
    }
  }
  return count;
}

}  // namespace densik::testing
