#include "metrics.h"

#include <arpa/inet.h>
#include <prometheus/text_serializer.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace densik::server {

prometheus::Histogram::BucketBoundaries DefaultLatencyBuckets() {
  return {5e-6, 1e-5,   2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3,
          1e-2, 2.5e-2, 5e-2,   0.1,  0.25, 0.5,    1.0,  2.5,  10.0};
}

void RefreshedRegistry::AddRefresh(std::function<void()> refresh) {
  std::lock_guard lock(mutex_);
  refreshes_.push_back(std::move(refresh));
}

std::vector<prometheus::MetricFamily> RefreshedRegistry::Collect() const {
  std::lock_guard lock(mutex_);
  for (const auto& refresh : refreshes_) refresh();
  return registry_->Collect();
}

std::string TextExposition(const prometheus::Collectable& metrics) {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, metrics.Collect());
  return out.str();
}

std::string MetricsListenAddress(const std::string& listen) {
  const auto fail = [&](const std::string& why) {
    throw std::invalid_argument("--metrics '" + listen + "': " + why +
                                " (expected PORT, 127.0.0.1:PORT, 0.0.0.0:PORT or [::1]:PORT)");
  };
  std::string host;
  std::string port = listen;
  if (listen.starts_with('[')) {
    const size_t close = listen.find("]:");
    if (close == std::string::npos) fail("an IPv6 address in brackets needs ':PORT'");
    host = listen.substr(1, close - 1);
    port = listen.substr(close + 2);
    in6_addr address6{};
    if (inet_pton(AF_INET6, host.c_str(), &address6) != 1) fail("not an IPv6 address");
  } else if (const size_t colon = listen.rfind(':'); colon != std::string::npos) {
    host = listen.substr(0, colon);
    port = listen.substr(colon + 1);
    if (host.empty() || host == "localhost") host = "127.0.0.1";
    in_addr address4{};
    if (inet_pton(AF_INET, host.c_str(), &address4) != 1) {
      fail(host.find(':') != std::string::npos ? "IPv6 addresses go in brackets"
                                               : "the host must be an IP address or localhost");
    }
  } else {
    host = "127.0.0.1";  // a bare port: loopback only
  }
  if (port.empty() || port.size() > 5 ||
      !std::all_of(port.begin(), port.end(), [](char c) { return c >= '0' && c <= '9'; }) ||
      std::stoi(port) > 65535) {
    fail("the port must be a number from 0 to 65535");
  }
  const std::string bound_port = std::to_string(std::stoi(port));
  return listen.starts_with('[') ? "[" + host + "]:" + bound_port : host + ":" + bound_port;
}

}  // namespace densik::server
