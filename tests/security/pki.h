// A throwaway public-key infrastructure made with the openssl command at test time, in a fresh
// temporary folder (removed at exit): a CA, a server certificate for 127.0.0.1, ::1 and
// localhost, a server certificate that names only densik.internal, a client certificate from the
// CA, and a second CA with a client certificate of its own. The same commands are documented in
// docs/SECURITY.md. EC P-256 keys: fast to generate, supported by gRPC.
#pragma once

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "../client/run_command.h"

namespace densik::testing {

class Pki {
 public:
  /// The PKI of this test process, made on first use.
  static const Pki& Get() {
    static const Pki pki;
    return pki;
  }

  std::filesystem::path dir;
  std::string ca, ca_key;                           // the CA that signs everything below
  std::string server_cert, server_key;              // SAN IP:127.0.0.1, IP:::1, DNS:localhost
  std::string named_server_cert, named_server_key;  // SAN DNS:densik.internal only
  std::string client_cert, client_key;              // clientAuth, signed by `ca`
  std::string other_ca, other_ca_key;               // an unrelated CA
  std::string rogue_client_cert, rogue_client_key;  // clientAuth, signed by `other_ca`
  std::string expired_cert, expired_key;  // as server_cert, valid for 0 days: expired 1 s later

  std::string Path(const std::string& name) const { return (dir / name).string(); }

 private:
  Pki() {
    char pattern[] = "/tmp/densik-pki-XXXXXX";
    if (::mkdtemp(pattern) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir = pattern;
    std::ofstream(dir / "pki.cnf") << kConfig;
    ca = Path("ca.pem");
    ca_key = Path("ca.key");
    MakeCa("densik test CA", ca, ca_key);
    other_ca = Path("other-ca.pem");
    other_ca_key = Path("other-ca.key");
    MakeCa("some other CA", other_ca, other_ca_key);
    server_cert = Path("server.pem");
    server_key = Path("server.key");
    MakeLeaf("localhost", "server_ext", ca, ca_key, server_cert, server_key, 2);
    named_server_cert = Path("named-server.pem");
    named_server_key = Path("named-server.key");
    MakeLeaf("densik.internal", "named_server_ext", ca, ca_key, named_server_cert, named_server_key,
             3);
    client_cert = Path("client.pem");
    client_key = Path("client.key");
    MakeLeaf("robot-controller-1", "client_ext", ca, ca_key, client_cert, client_key, 4);
    rogue_client_cert = Path("rogue-client.pem");
    rogue_client_key = Path("rogue-client.key");
    MakeLeaf("intruder", "client_ext", other_ca, other_ca_key, rogue_client_cert, rogue_client_key,
             5);
    expired_cert = Path("expired.pem");
    expired_key = Path("expired.key");
    MakeLeaf("localhost", "server_ext", ca, ca_key, expired_cert, expired_key, 6, 0);
  }
  ~Pki() {
    std::error_code ignored;
    std::filesystem::remove_all(dir, ignored);
  }

  static constexpr const char* kConfig = R"(# openssl configuration of the test PKI
[req]
distinguished_name = dn
prompt = no
[dn]
CN = unused
[ca_ext]
basicConstraints = critical, CA:TRUE
keyUsage = critical, keyCertSign, cRLSign
subjectKeyIdentifier = hash
[server_ext]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyEncipherment
extendedKeyUsage = serverAuth
subjectAltName = IP:127.0.0.1, IP:::1, DNS:localhost
authorityKeyIdentifier = keyid
[named_server_ext]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature, keyEncipherment
extendedKeyUsage = serverAuth
subjectAltName = DNS:densik.internal
authorityKeyIdentifier = keyid
[client_ext]
basicConstraints = critical, CA:FALSE
keyUsage = critical, digitalSignature
extendedKeyUsage = clientAuth
authorityKeyIdentifier = keyid
)";

  void Run(const std::string& args) const {
    const std::string command = std::string(DENSIK_OPENSSL) + " " + args + " 2>&1";
    const CommandResult r = RunCommand(command);
    if (r.exit_code != 0) throw std::runtime_error("failed: " + command + "\n" + r.out);
  }

  std::string Config() const { return Path("pki.cnf"); }

  void MakeCa(const std::string& name, const std::string& cert, const std::string& key) const {
    Run("req -x509 -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -noenc -days 2 -subj "
        "'/CN=" +
        name + "' -config " + Config() + " -extensions ca_ext -keyout " + key + " -out " + cert);
  }

  void MakeLeaf(const std::string& name, const std::string& extensions, const std::string& ca_cert,
                const std::string& ca_key_file, const std::string& cert, const std::string& key,
                int serial, int days = 2) const {
    const std::string csr = cert + ".csr";
    Run("req -new -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -noenc -subj '/CN=" + name +
        "' -config " + Config() + " -keyout " + key + " -out " + csr);
    Run("x509 -req -in " + csr + " -CA " + ca_cert + " -CAkey " + ca_key_file + " -set_serial " +
        std::to_string(serial) + " -days " + std::to_string(days) + " -extfile " + Config() +
        " -extensions " + extensions + " -out " + cert);
  }
};

}  // namespace densik::testing
