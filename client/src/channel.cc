// A Client's channel: its service config (load balancing, gRPC's retries) and arguments.
#include "densik/channel.h"

#include <grpcpp/support/channel_arguments.h>

#include <nlohmann/json.hpp>
#include <utility>

#include "densik/wire/service_name.h"

namespace densik {

namespace {

// A protobuf Duration in JSON: seconds with a unit, as "0.100s".
std::string JsonSeconds(std::chrono::milliseconds d) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.3fs", static_cast<double>(d.count()) / 1000.0);
  return text;
}

}  // namespace

std::string ServiceConfigJson(const ClientOptions& options) {
  // Arrays are made explicitly: a one-element braced list is copied, not wrapped in an array,
  // by some compilers (clang; CWG 2137).
  using Json = nlohmann::ordered_json;
  Json config;
  config["loadBalancingConfig"] =
      Json::array({Json::object({{options.load_balancing, Json::object()}})});
  if (options.retry.max_attempts > 1) {
    const RetryPolicy& retry = options.retry;
    Json method;
    method["name"] = Json::array({Json::object({{"service", wire::kServiceName}}),
                                  Json::object({{"service", "grpc.health.v1.Health"}})});
    method["retryPolicy"] = {{"maxAttempts", retry.max_attempts},
                             {"initialBackoff", JsonSeconds(retry.initial_backoff)},
                             {"maxBackoff", JsonSeconds(retry.max_backoff)},
                             {"backoffMultiplier", retry.backoff_multiplier},
                             {"retryableStatusCodes", Json::array({"UNAVAILABLE", "CANCELLED"})}};
    config["methodConfig"] = Json::array({method});
  }
  return config.dump();
}

std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options) {
  grpc::ChannelArguments args;
  args.SetServiceConfigJSON(ServiceConfigJson(options));
  args.SetInt(GRPC_ARG_ENABLE_RETRIES, 1);
  // A subchannel pool of the channel's own instead of the process-wide one.
  if (options.own_connections) args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  args.SetMaxReceiveMessageSize(options.max_message_bytes);
  args.SetMaxSendMessageSize(options.max_message_bytes);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS,
              static_cast<int>(options.min_reconnect_backoff.count()));
  args.SetInt(GRPC_ARG_MIN_RECONNECT_BACKOFF_MS, static_cast<int>(options.connect_timeout.count()));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS,
              static_cast<int>(options.max_reconnect_backoff.count()));
  return CreateChannel(target, options.tls, std::move(args));
}

}  // namespace densik
