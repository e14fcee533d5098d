// Channels to densik-server: transport security (TLS, mutual TLS), the options of a Client's
// channel and the service config (load balancing, gRPC's retries) installed on it.
#pragma once

#include <chrono>
#include <memory>
#include <string>

#include <grpcpp/channel.h>
#include <grpcpp/security/credentials.h>
#include <grpcpp/support/channel_arguments.h>

namespace densik {

/// gRPC's retry policy for UNAVAILABLE and server-side CANCELLED (see gRFC A6; a call the
/// caller cancels itself is never retried). gRPC draws each backoff uniformly from
/// [0, current backoff] and caps attempts at 5.
struct RetryPolicy {
  int max_attempts = 5;  ///< Including the first; 1 disables retries.
  std::chrono::milliseconds initial_backoff{100};
  std::chrono::milliseconds max_backoff{2000};
  double backoff_multiplier = 2.0;
  /// Past gRPC's attempts, the client itself retries a call that still ends UNAVAILABLE (a
  /// server restarting, or listening but not SERVING yet) until the call's deadline, with the
  /// same exponential backoff (each wait drawn in [1/2, 1] of the current backoff). Every densik
  /// RPC is idempotent, so this never duplicates an effect. Off by default: a caller that
  /// would rather fail fast (and fail over itself) keeps gRPC's bounded attempts.
  bool until_deadline = false;
};

/// Transport security of a channel (TLS, or mutual TLS with a client certificate). The PEM
/// contents, not file names: TlsOptions::FromFiles reads them from files.
struct TlsOptions {
  bool enabled = false;  ///< false: plaintext (every other field is ignored).
  /// PEM CA certificate(s) that the server's certificate must chain to; empty: gRPC's default
  /// roots (GRPC_DEFAULT_SSL_ROOTS_FILE_PATH, else the system's).
  std::string root_certs;
  /// PEM client certificate chain and its private key, for servers that require client
  /// certificates (mTLS). Both or neither.
  std::string cert_chain;
  std::string private_key;
  /// The name checked against the server's certificate instead of the target's host
  /// (gRPC's ssl_target_name_override), e.g. when dialling an IP address the certificate does
  /// not name. Empty: the target's host.
  std::string server_name_override;

  /// TLS options from PEM files; an empty path leaves its field empty.
  /// @throws std::runtime_error naming the file when one cannot be read or is empty.
  static TlsOptions FromFiles(const std::string& root_certs_file,
                              const std::string& cert_chain_file = "",
                              const std::string& private_key_file = "",
                              std::string server_name_override = "");
};

/// The contents of a PEM file ("" for an empty path).
/// @throws std::runtime_error naming the file when it cannot be read or is empty.
std::string ReadPemFile(const std::string& path);

/// The channel credentials of `tls`: grpc::SslCredentials when enabled, else insecure.
/// @throws std::invalid_argument when only one of cert_chain and private_key is set.
std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const TlsOptions& tls);

/// Creates a channel with the credentials of `tls` (and its server-name override added to
/// `args`). Every densik tool makes its channels through this or MakeChannel.
std::shared_ptr<grpc::Channel> CreateChannel(const std::string& target, const TlsOptions& tls,
                                             grpc::ChannelArguments args = {});

/// Options of a Client and its channel.
struct ClientOptions {
  /// Deadline of a unary call made without one: now + timeout.
  std::chrono::milliseconds timeout{5000};
  /// Deadline of a SolveStream session (the whole stream) opened without one.
  std::chrono::milliseconds stream_timeout{std::chrono::hours(1)};
  /// "round_robin" spreads calls over every address the target resolves to; "pick_first"
  /// sticks to one.
  std::string load_balancing = "round_robin";
  RetryPolicy retry;
  /// Largest message sent or received (a big SolveBatch answer or an inline grid).
  int max_message_bytes = 64 << 20;
  /// Reconnection backoff after a lost connection: low, so that a restarted server is found
  /// again within the retry window.
  std::chrono::milliseconds min_reconnect_backoff{100};
  std::chrono::milliseconds max_reconnect_backoff{1000};
  /// How long one connection attempt (TCP connect, TLS handshake, HTTP/2 settings) may take
  /// before gRPC abandons it: its MIN_CONNECT_TIMEOUT, which the channel argument
  /// GRPC_ARG_MIN_RECONNECT_BACKOFF_MS sets. Kept apart from the backoff above: at 100 ms a TLS
  /// handshake on a busy machine or a distant network did not fit, and every attempt failed.
  std::chrono::milliseconds connect_timeout{5000};
  /// Plaintext by default; see TlsOptions.
  TlsOptions tls;
  /// gRPC's wait_for_ready on every call and stream: while the channel cannot connect (the
  /// server down or restarting), calls wait for it until their deadline instead of failing at
  /// once with UNAVAILABLE. Off by default (fail fast).
  bool wait_for_ready = false;
  /// Whether the channel's connections are its own. By default gRPC shares one connection per
  /// server address among every channel of a process that has the same options, so two Clients
  /// of one target send over one TCP connection; with this set, each Client connects on its
  /// own (what several controllers in one process, or a load generator standing for them, do).
  bool own_connections = false;
};

/// The service config JSON a Client installs on its channel: loadBalancingConfig from
/// `options.load_balancing` and a retryPolicy on UNAVAILABLE and CANCELLED for every densik
/// method (all are idempotent).
std::string ServiceConfigJson(const ClientOptions& options);

/// Opens a channel with the service config and channel arguments of `options`.
/// @param target a gRPC target: "HOST:PORT", "dns:///host:port",
///        "ipv4:127.0.0.1:5001,127.0.0.1:5002", "ipv6:[::1]:5001", "unix:/path".
std::shared_ptr<grpc::Channel> MakeChannel(const std::string& target,
                                           const ClientOptions& options = {});

}  // namespace densik
