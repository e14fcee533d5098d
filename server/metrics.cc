#include "metrics.h"

#include <arpa/inet.h>
#include <civetweb.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace densik::server {

Histogram::Histogram(std::vector<double> upper_bounds)
    : upper_bounds_(std::move(upper_bounds)),
      counts_(new std::atomic<uint64_t>[upper_bounds_.size() + 1]) {
  if (!std::is_sorted(upper_bounds_.begin(), upper_bounds_.end())) {
    throw std::invalid_argument("histogram: bucket bounds must ascend");
  }
  for (size_t k = 0; k <= upper_bounds_.size(); ++k) counts_[k].store(0);
}

void Histogram::Observe(double value) {
  const size_t k = static_cast<size_t>(
      std::lower_bound(upper_bounds_.begin(), upper_bounds_.end(), value) - upper_bounds_.begin());
  counts_[k].fetch_add(1, std::memory_order_relaxed);
  count_.fetch_add(1, std::memory_order_relaxed);
  double sum = sum_.load(std::memory_order_relaxed);
  while (!sum_.compare_exchange_weak(sum, sum + value, std::memory_order_relaxed)) {
  }
}

template <typename Metric>
Metric& Family<Metric>::With(const LabelValues& values) {
  if (values.size() != label_names_.size()) {
    throw std::invalid_argument("metrics: " + name_ + " takes " +
                                std::to_string(label_names_.size()) + " label values");
  }
  std::lock_guard lock(mutex_);
  std::unique_ptr<Metric>& child = children_[values];
  if (!child) child = make_();
  return *child;
}

template <typename Metric>
void Family<Metric>::ForEach(
    const std::function<void(const LabelValues&, const Metric&)>& visit) const {
  std::lock_guard lock(mutex_);
  for (const auto& [labels, metric] : children_) visit(labels, *metric);
}

template class Family<Counter>;
template class Family<Gauge>;
template class Family<Histogram>;

std::vector<double> DefaultLatencyBuckets() {
  return {5e-6, 1e-5,   2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3,
          1e-2, 2.5e-2, 5e-2,   0.1,  0.25, 0.5,    1.0,  2.5,  10.0};
}

Family<Counter>& MetricsRegistry::AddCounter(const std::string& name, const std::string& help,
                                             std::vector<std::string> label_names) {
  std::lock_guard lock(mutex_);
  counters_.push_back(std::make_unique<Family<Counter>>(
      name, help, std::move(label_names), [] { return std::make_unique<Counter>(); }));
  return *counters_.back();
}

Family<Gauge>& MetricsRegistry::AddGauge(const std::string& name, const std::string& help,
                                         std::vector<std::string> label_names) {
  std::lock_guard lock(mutex_);
  gauges_.push_back(std::make_unique<Family<Gauge>>(name, help, std::move(label_names),
                                                    [] { return std::make_unique<Gauge>(); }));
  return *gauges_.back();
}

Family<Histogram>& MetricsRegistry::AddHistogram(const std::string& name, const std::string& help,
                                                 std::vector<std::string> label_names,
                                                 std::vector<double> upper_bounds) {
  std::lock_guard lock(mutex_);
  histograms_.push_back(std::make_unique<Family<Histogram>>(
      name, help, std::move(label_names),
      [upper_bounds] { return std::make_unique<Histogram>(upper_bounds); }));
  return *histograms_.back();
}

void MetricsRegistry::AddCollector(std::function<void()> collect) {
  std::lock_guard lock(mutex_);
  collectors_.push_back(std::move(collect));
}

namespace {

// Label value escaping of the text format: backslash, double quote and newline.
std::string Escape(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') {
      out.push_back('\\');
      out.push_back(c);
    } else if (c == '\n') {
      out += "\\n";
    } else {
      out.push_back(c);
    }
  }
  return out;
}

std::string Labels(const std::vector<std::string>& names, const LabelValues& values,
                   const std::string& extra = "") {
  std::string out;
  for (size_t k = 0; k < names.size(); ++k) {
    if (!out.empty()) out += ",";
    out += names[k] + "=\"" + Escape(values[k]) + "\"";
  }
  if (!extra.empty()) out += (out.empty() ? "" : ",") + extra;
  return out.empty() ? "" : "{" + out + "}";
}

std::string Number(double value) {
  if (std::isinf(value)) return value > 0 ? "+Inf" : "-Inf";
  if (std::isnan(value)) return "NaN";
  std::ostringstream s;
  s.precision(17);
  s << value;
  return s.str();
}

template <typename Metric>
void Header(std::ostringstream& out, const Family<Metric>& family, const char* type) {
  out << "# HELP " << family.name() << " " << family.help() << "\n";
  out << "# TYPE " << family.name() << " " << type << "\n";
}

}  // namespace

std::string MetricsRegistry::Expose() const {
  std::lock_guard lock(mutex_);
  for (const auto& collect : collectors_) collect();
  std::ostringstream out;
  for (const auto& family : counters_) {
    Header(out, *family, "counter");
    family->ForEach([&](const LabelValues& labels, const Counter& c) {
      out << family->name() << Labels(family->label_names(), labels) << " " << c.value() << "\n";
    });
  }
  for (const auto& family : gauges_) {
    Header(out, *family, "gauge");
    family->ForEach([&](const LabelValues& labels, const Gauge& g) {
      out << family->name() << Labels(family->label_names(), labels) << " " << Number(g.value())
          << "\n";
    });
  }
  for (const auto& family : histograms_) {
    Header(out, *family, "histogram");
    family->ForEach([&](const LabelValues& labels, const Histogram& h) {
      uint64_t cumulative = 0;
      const auto& bounds = h.upper_bounds();
      for (size_t k = 0; k <= bounds.size(); ++k) {
        cumulative += h.bucket_count(k);
        const double le = k < bounds.size() ? bounds[k] : std::numeric_limits<double>::infinity();
        out << family->name() << "_bucket"
            << Labels(family->label_names(), labels, "le=\"" + Number(le) + "\"") << " "
            << cumulative << "\n";
      }
      out << family->name() << "_sum" << Labels(family->label_names(), labels) << " "
          << Number(h.sum()) << "\n";
      out << family->name() << "_count" << Labels(family->label_names(), labels) << " " << h.count()
          << "\n";
    });
  }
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

MetricsHttpServer::MetricsHttpServer(const MetricsRegistry& registry, const std::string& listen)
    : registry_(registry) {
  mg_init_library(0);
  // civetweb takes "HOST:PORT", "[V6HOST]:PORT" or a bare port (all interfaces): Server passes
  // the address through MetricsListenAddress first, so a bare port never reaches it.
  const char* options[] = {"listening_ports", listen.c_str(), "num_threads", "2", nullptr};
  mg_callbacks callbacks{};
  context_ = mg_start(&callbacks, nullptr, options);
  if (context_ == nullptr) {
    mg_exit_library();
    throw std::runtime_error("metrics: cannot listen on " + listen);
  }
  mg_set_request_handler(context_, "/metrics", &MetricsHttpServer::Handle, this);
  mg_server_port ports[4];
  const int n = mg_get_server_ports(context_, 4, ports);
  port_ = n > 0 ? ports[0].port : 0;
}

MetricsHttpServer::~MetricsHttpServer() {
  mg_stop(context_);
  mg_exit_library();
}

int MetricsHttpServer::Handle(mg_connection* connection, void* self) {
  const std::string body = static_cast<MetricsHttpServer*>(self)->registry_.Expose();
  mg_printf(connection,
            "HTTP/1.1 200 OK\r\nContent-Type: text/plain; version=0.0.4; charset=utf-8\r\n"
            "Content-Length: %zu\r\nConnection: close\r\n\r\n",
            body.size());
  mg_write(connection, body.data(), body.size());
  return 200;
}

}  // namespace densik::server
