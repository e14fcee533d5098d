#include "tls.h"

#include <grpcpp/security/server_credentials.h>
#include <openssl/bio.h>
#include <openssl/crypto.h>
#include <openssl/err.h>
#include <openssl/evp.h>
#include <openssl/pem.h>
#include <openssl/x509.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "densik/wire/openssl_init.h"

namespace densik::server {

namespace {

struct BioFree {
  void operator()(BIO* b) const { BIO_free(b); }
};
struct X509Free {
  void operator()(X509* x) const { X509_free(x); }
};
struct KeyFree {
  void operator()(EVP_PKEY* k) const { EVP_PKEY_free(k); }
};
using X509Ptr = std::unique_ptr<X509, X509Free>;
using KeyPtr = std::unique_ptr<EVP_PKEY, KeyFree>;

[[noreturn]] void Fail(const std::string& flag, const std::string& path, const std::string& what) {
  ERR_clear_error();
  throw std::invalid_argument(flag + " '" + path + "': " + what);
}

std::string ReadFile(const std::string& flag, const std::string& path) {
  std::error_code error;
  if (std::filesystem::is_directory(path, error)) Fail(flag, path, "is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(flag, path, std::string("cannot read: ") + std::strerror(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) Fail(flag, path, "cannot read");
  if (text.str().empty()) Fail(flag, path, "is empty");
  return text.str();
}

std::unique_ptr<BIO, BioFree> MemoryBio(const std::string& pem) {
  return std::unique_ptr<BIO, BioFree>(BIO_new_mem_buf(pem.data(), static_cast<int>(pem.size())));
}

// Every certificate of a PEM file, the first one first. Fails when there is none.
std::vector<X509Ptr> ParseCertificates(const std::string& flag, const std::string& path,
                                       const std::string& pem) {
  std::vector<X509Ptr> certificates;
  auto bio = MemoryBio(pem);
  while (X509* x = PEM_read_bio_X509(bio.get(), nullptr, nullptr, nullptr)) {
    certificates.emplace_back(x);
  }
  ERR_clear_error();  // the loop ends on "no start line"
  if (certificates.empty()) Fail(flag, path, "no PEM certificate in the file");
  for (const X509Ptr& x : certificates) {
    if (X509_cmp_current_time(X509_get0_notAfter(x.get())) < 0) {
      Fail(flag, path, "a certificate in the file has expired");
    }
  }
  return certificates;
}

KeyPtr ParseKey(const std::string& flag, const std::string& path, const std::string& pem) {
  auto bio = MemoryBio(pem);
  // A callback that supplies no passphrase: an encrypted key fails here instead of prompting.
  KeyPtr key(PEM_read_bio_PrivateKey(
      bio.get(), nullptr, [](char*, int, int, void*) { return 0; }, nullptr));
  if (!key) Fail(flag, path, "no PEM private key in the file (or it is encrypted)");
  return key;
}

}  // namespace

std::string TransportDescription(const TlsConfig& tls) {
  if (!tls.enabled()) return "plaintext";
  return tls.mutual() ? "mutual TLS (client certificates required)" : "TLS";
}

std::shared_ptr<grpc::ServerCredentials> MakeServerCredentials(const TlsConfig& tls) {
  wire::InitOpenSslWithoutExitHandler();
  if (!tls.enabled()) return grpc::InsecureServerCredentials();
  if (tls.cert_file.empty() || tls.key_file.empty()) {
    throw std::invalid_argument(tls.cert_file.empty()
                                    ? (tls.key_file.empty()
                                           ? "--tls-client-ca needs --tls-cert and --tls-key"
                                           : "--tls-key needs --tls-cert")
                                    : "--tls-cert needs --tls-key");
  }
  const std::string cert_pem = ReadFile("--tls-cert", tls.cert_file);
  const std::string key_pem = ReadFile("--tls-key", tls.key_file);
  const std::vector<X509Ptr> chain = ParseCertificates("--tls-cert", tls.cert_file, cert_pem);
  const KeyPtr key = ParseKey("--tls-key", tls.key_file, key_pem);
  if (X509_check_private_key(chain.front().get(), key.get()) != 1) {
    Fail("--tls-key", tls.key_file,
         "does not match the certificate of --tls-cert '" + tls.cert_file + "'");
  }

  grpc::SslServerCredentialsOptions options(
      tls.mutual() ? GRPC_SSL_REQUEST_AND_REQUIRE_CLIENT_CERTIFICATE_AND_VERIFY
                   : GRPC_SSL_DONT_REQUEST_CLIENT_CERTIFICATE);
  options.pem_key_cert_pairs.push_back({key_pem, cert_pem});
  if (tls.mutual()) {
    options.pem_root_certs = ReadFile("--tls-client-ca", tls.client_ca_file);
    ParseCertificates("--tls-client-ca", tls.client_ca_file, options.pem_root_certs);
  }
  return grpc::SslServerCredentials(options);
}

}  // namespace densik::server
