// Channel credentials of densik's clients: the one place where a tool or the Client turns
// TlsOptions into grpc::SslCredentials (or plaintext) and a channel.
#include <grpcpp/create_channel.h>
#include <grpcpp/security/credentials.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "densik/client.h"
#include "densik/wire/openssl_init.h"

namespace densik {

std::string ReadPemFile(const std::string& path) {
  if (path.empty()) return {};
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error("cannot read '" + path + "': " + std::strerror(errno));
  }
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().empty()) throw std::runtime_error("'" + path + "' is empty");
  return text.str();
}

TlsOptions TlsOptions::FromFiles(const std::string& root_certs_file,
                                 const std::string& cert_chain_file,
                                 const std::string& private_key_file,
                                 std::string server_name_override) {
  TlsOptions tls;
  tls.enabled = true;
  tls.root_certs = ReadPemFile(root_certs_file);
  tls.cert_chain = ReadPemFile(cert_chain_file);
  tls.private_key = ReadPemFile(private_key_file);
  tls.server_name_override = std::move(server_name_override);
  return tls;
}

std::shared_ptr<grpc::ChannelCredentials> MakeChannelCredentials(const TlsOptions& tls) {
  wire::InitOpenSslWithoutExitHandler();
  if (!tls.enabled) return grpc::InsecureChannelCredentials();
  if (tls.cert_chain.empty() != tls.private_key.empty()) {
    throw std::invalid_argument(
        "TLS: a client certificate needs its private key and a key its certificate");
  }
  grpc::SslCredentialsOptions ssl;
  ssl.pem_root_certs = tls.root_certs;
  ssl.pem_cert_chain = tls.cert_chain;
  ssl.pem_private_key = tls.private_key;
  return grpc::SslCredentials(ssl);
}

std::shared_ptr<grpc::Channel> CreateChannel(const std::string& target, const TlsOptions& tls,
                                             grpc::ChannelArguments args) {
  if (tls.enabled && !tls.server_name_override.empty()) {
    args.SetSslTargetNameOverride(tls.server_name_override);
  }
  return grpc::CreateCustomChannel(target, MakeChannelCredentials(tls), args);
}

}  // namespace densik
