// Transport security of densik-server: TLS and mutual TLS from PEM files (--tls-cert,
// --tls-key, --tls-client-ca), checked at start-up so that a wrong file fails with a message
// naming its flag instead of failing every handshake later.
#pragma once

#include <memory>
#include <string>

namespace grpc {
class ServerCredentials;
}

namespace densik::server {

struct TlsConfig {
  std::string cert_file;       ///< --tls-cert: PEM certificate chain, the server's first.
  std::string key_file;        ///< --tls-key: its PEM private key (unencrypted).
  std::string client_ca_file;  ///< --tls-client-ca: PEM CA(s) of client certificates; set = mTLS.

  /// Whether any TLS file is set (then cert_file and key_file must both be).
  bool enabled() const {
    return !cert_file.empty() || !key_file.empty() || !client_ca_file.empty();
  }
  /// Mutual TLS: every client must present a certificate that chains to client_ca_file.
  bool mutual() const { return !client_ca_file.empty(); }
};

/// "plaintext", "TLS" or "mutual TLS (client certificates required)", for the start-up log.
std::string TransportDescription(const TlsConfig& tls);

/// Reads and checks the files and returns the server's credentials: grpc::SslServerCredentials
/// (with GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY under mTLS), or insecure
/// credentials when TLS is off.
/// @throws std::invalid_argument naming the flag of a file that is missing, unreadable, empty,
///         not PEM, expired, or a key that does not match the certificate; or when
///         --tls-cert / --tls-key come alone.
std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsConfig& tls);

}  // namespace densik::server
