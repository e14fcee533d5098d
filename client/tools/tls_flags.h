// The TLS flags of every densik client tool (densik-cli, densik-loadtest, densik-health-probe,
// densik-bench-client), so that they are spelled and checked the same way everywhere:
//   --tls                 TLS with gRPC's default roots
//   --tls-ca FILE         TLS, trusting the CA certificate(s) in FILE (PEM)
//   --tls-cert FILE       client certificate for mutual TLS (PEM), with --tls-key
//   --tls-key FILE        its private key (PEM, unencrypted)
//   --tls-server-name N   the name to check the server's certificate against
// Any of them turns TLS on; without them the channel is plaintext.
#pragma once

#include <CLI/CLI.hpp>

#include <stdexcept>
#include <string>

#include "densik/client.h"

namespace densik::tools {

struct TlsFlags {
  bool tls = false;
  std::string ca_file;
  std::string cert_file;
  std::string key_file;
  std::string server_name;

  bool enabled() const {
    return tls || !ca_file.empty() || !cert_file.empty() || !key_file.empty() ||
           !server_name.empty();
  }

  /// The options these flags describe, with the files read.
  /// @throws std::runtime_error naming the flag whose file cannot be read.
  TlsOptions Load() const {
    TlsOptions options;
    if (!enabled()) return options;
    options.enabled = true;
    options.server_name_override = server_name;
    options.root_certs = Read("--tls-ca", ca_file);
    options.cert_chain = Read("--tls-cert", cert_file);
    options.private_key = Read("--tls-key", key_file);
    return options;
  }

 private:
  static std::string Read(const char* flag, const std::string& file) {
    if (file.empty()) return {};
    try {
      return ReadPemFile(file);
    } catch (const std::exception& e) {
      throw std::runtime_error(std::string(flag) + ": " + e.what());
    }
  }
};

/// Adds the TLS flags to `app` (see the file comment).
inline void AddTlsFlags(CLI::App& app, TlsFlags& flags) {
  app.add_flag("--tls", flags.tls, "TLS with gRPC's default root certificates");
  app.add_option("--tls-ca", flags.ca_file, "TLS: CA certificate(s) to trust (PEM)");
  CLI::Option* cert =
      app.add_option("--tls-cert", flags.cert_file, "mutual TLS: client certificate (PEM)");
  CLI::Option* key =
      app.add_option("--tls-key", flags.key_file, "mutual TLS: client private key (PEM)");
  cert->needs(key);
  key->needs(cert);
  app.add_option("--tls-server-name", flags.server_name,
                 "TLS: name to verify the server's certificate against (default: the host)");
}

}  // namespace densik::tools
