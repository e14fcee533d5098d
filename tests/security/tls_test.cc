// TLS and mutual TLS between densik::Client and an in-process densik-server, with certificates
// made by openssl for this run (pki.h): who gets an answer and who is refused.
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <string>
#include <thread>

#include "densik/client.h"
#include "pki.h"
#include "server.h"

namespace densik {
namespace {

using namespace std::chrono_literals;
using testing::Pki;

const Pose2 kTarget(10.0, 3.0, 0.5);  // converges in free space (paper-17)

std::unique_ptr<server::Server> StartServer(const server::TlsConfig& tls) {
  server::ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.metrics_listen.clear();
  config.cache_dir = DENSIK_TEST_CACHE_DIR;
  config.threads = 2;
  config.tls = tls;
  auto s = std::make_unique<server::Server>(config);
  s->Start();
  s->LoadDensities();
  return s;
}

server::TlsConfig Tls(std::string cert, std::string key, std::string client_ca = "") {
  server::TlsConfig tls;
  tls.cert_file = std::move(cert);
  tls.key_file = std::move(key);
  tls.client_ca_file = std::move(client_ca);
  return tls;
}

server::TlsConfig ServerTls(bool mutual) {
  const Pki& pki = Pki::Get();
  return Tls(pki.server_cert, pki.server_key, mutual ? pki.ca : "");
}

std::string Address(const server::Server& s) { return "127.0.0.1:" + std::to_string(s.port()); }

// One Solve with one attempt (no retries) and a bounded deadline.
SolveResult SolveOnce(const std::string& address, const TlsOptions& tls) {
  ClientOptions options;
  options.tls = tls;
  options.retry.max_attempts = 1;
  options.timeout = 10s;
  Client client(address, options);
  return client.Solve(kTarget);
}

TlsOptions DefaultRoots() {
  TlsOptions tls;
  tls.enabled = true;
  return tls;
}

TlsOptions Trusting(const std::string& ca_file) { return TlsOptions::FromFiles(ca_file); }

TlsOptions WithClientCert(const std::string& ca_file, const std::string& cert,
                          const std::string& key) {
  return TlsOptions::FromFiles(ca_file, cert, key);
}

void ExpectAnswered(const SolveResult& r) {
  ASSERT_TRUE(r.ok()) << StatusCodeName(r.status.error_code()) << ": " << r.status.error_message();
  EXPECT_EQ(r.outcome, v1::OUTCOME_CONVERGED);
  EXPECT_EQ(r.solution.states.size(), 17u);
}

void ExpectRefused(const SolveResult& r) {
  EXPECT_EQ(r.status.error_code(), grpc::StatusCode::UNAVAILABLE)
      << StatusCodeName(r.status.error_code()) << ": " << r.status.error_message();
  EXPECT_TRUE(r.solution.states.empty());
  EXPECT_EQ(r.outcome, v1::OUTCOME_UNSPECIFIED);
}

TEST(TlsTest, TrustedCaSolvesPingsAndStreams) {
  auto server = StartServer(ServerTls(false));
  const TlsOptions tls = Trusting(Pki::Get().ca);
  ExpectAnswered(SolveOnce(Address(*server), tls));

  ClientOptions options;
  options.tls = tls;
  Client client(Address(*server), options);
  EXPECT_TRUE(client.Ping(std::chrono::system_clock::now() + 10s).ok());
  EXPECT_TRUE(client.Health("", std::chrono::system_clock::now() + 10s).serving);
  auto session = client.OpenSession({}, {}, std::chrono::system_clock::now() + 30s);
  ExpectAnswered(session->Solve(kTarget));
  EXPECT_TRUE(session->Close().ok());
  // "localhost" is in the certificate too.
  ExpectAnswered(SolveOnce("localhost:" + std::to_string(server->port()), tls));
}

TEST(TlsTest, PlaintextClientIsRefused) {
  auto server = StartServer(ServerTls(false));
  ExpectRefused(SolveOnce(Address(*server), TlsOptions{}));
}

TEST(TlsTest, ClientThatDoesNotTrustTheServerCaIsRefused) {
  auto server = StartServer(ServerTls(false));
  ExpectRefused(SolveOnce(Address(*server), Trusting(Pki::Get().other_ca)));
  // gRPC's default roots (the system's) do not hold the test CA either.
  ExpectRefused(SolveOnce(Address(*server), DefaultRoots()));
}

TEST(TlsTest, TlsClientAgainstPlaintextServerFails) {
  auto server = StartServer(server::TlsConfig{});
  ExpectRefused(SolveOnce(Address(*server), Trusting(Pki::Get().ca)));
  ExpectAnswered(SolveOnce(Address(*server), TlsOptions{}));
}

TEST(TlsTest, ServerNameOverrideChecksTheCertificateAgainstAnotherName) {
  const Pki& pki = Pki::Get();
  auto server = StartServer(Tls(pki.named_server_cert, pki.named_server_key));
  // The certificate names densik.internal only: dialling 127.0.0.1 does not match it...
  ExpectRefused(SolveOnce(Address(*server), Trusting(pki.ca)));
  // ...unless the client checks it against that name, and then only that name.
  TlsOptions tls = Trusting(pki.ca);
  tls.server_name_override = "densik.internal";
  ExpectAnswered(SolveOnce(Address(*server), tls));
  tls.server_name_override = "other.internal";
  ExpectRefused(SolveOnce(Address(*server), tls));
}

TEST(MutualTlsTest, ValidClientCertificateSolves) {
  const Pki& pki = Pki::Get();
  auto server = StartServer(ServerTls(true));
  ExpectAnswered(
      SolveOnce(Address(*server), WithClientCert(pki.ca, pki.client_cert, pki.client_key)));
}

TEST(MutualTlsTest, ClientWithoutCertificateIsRefused) {
  const Pki& pki = Pki::Get();
  auto server = StartServer(ServerTls(true));
  ExpectRefused(SolveOnce(Address(*server), Trusting(pki.ca)));
  ExpectRefused(SolveOnce(Address(*server), TlsOptions{}));  // nor plaintext
  // The server keeps serving those who have one.
  ExpectAnswered(
      SolveOnce(Address(*server), WithClientCert(pki.ca, pki.client_cert, pki.client_key)));
}

TEST(MutualTlsTest, ClientCertificateFromAnotherCaIsRefused) {
  const Pki& pki = Pki::Get();
  auto server = StartServer(ServerTls(true));
  ExpectRefused(SolveOnce(Address(*server),
                          WithClientCert(pki.ca, pki.rogue_client_cert, pki.rogue_client_key)));
  ExpectAnswered(
      SolveOnce(Address(*server), WithClientCert(pki.ca, pki.client_cert, pki.client_key)));
}

TEST(ClientTlsOptionsTest, FilesAreReadOrNamedInTheError) {
  const Pki& pki = Pki::Get();
  const TlsOptions tls = TlsOptions::FromFiles(pki.ca, pki.client_cert, pki.client_key, "name");
  EXPECT_TRUE(tls.enabled);
  EXPECT_NE(tls.root_certs.find("BEGIN CERTIFICATE"), std::string::npos);
  EXPECT_NE(tls.cert_chain.find("BEGIN CERTIFICATE"), std::string::npos);
  EXPECT_NE(tls.private_key.find("PRIVATE KEY"), std::string::npos);
  EXPECT_EQ(tls.server_name_override, "name");
  try {
    TlsOptions::FromFiles(pki.Path("missing.pem"));
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.pem"), std::string::npos) << e.what();
  }
  // A certificate without its key cannot make credentials.
  TlsOptions half = Trusting(pki.ca);
  half.cert_chain = tls.cert_chain;
  EXPECT_THROW(MakeChannelCredentials(half), std::invalid_argument);
}

// The server checks its files before it listens; each error names the flag.
void ExpectConfigError(const server::TlsConfig& tls, const std::string& expected) {
  server::ServerConfig config;
  config.listen = "127.0.0.1:0";
  config.metrics_listen.clear();
  config.tls = tls;
  try {
    server::Server s(config);
    FAIL() << "accepted; expected: " << expected;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
  }
}

TEST(ServerTlsConfigTest, BadFilesAreStartUpErrorsNamingTheFlag) {
  const Pki& pki = Pki::Get();
  ExpectConfigError(Tls(pki.Path("nope.pem"), pki.server_key),
                    "--tls-cert '" + pki.Path("nope.pem") + "': cannot read: No such file");
  ExpectConfigError(Tls(pki.server_cert, pki.Path("nope.key")),
                    "--tls-key '" + pki.Path("nope.key") + "': cannot read");
  ExpectConfigError(Tls(pki.server_cert, pki.client_key),
                    "--tls-key '" + pki.client_key + "': does not match the certificate");
  ExpectConfigError(Tls(pki.server_key, pki.server_key),
                    "--tls-cert '" + pki.server_key + "': no PEM certificate");
  ExpectConfigError(Tls(pki.server_cert, pki.server_cert),
                    "--tls-key '" + pki.server_cert + "': no PEM private key");
  ExpectConfigError(Tls(pki.server_cert, pki.server_key, pki.Path("x")),
                    "--tls-client-ca '" + pki.Path("x") + "': cannot read");
  ExpectConfigError(Tls(pki.server_cert, pki.server_key, pki.dir.string()), "is a directory");
  ExpectConfigError(Tls(pki.server_cert, ""), "--tls-cert needs --tls-key");
  ExpectConfigError(Tls("", pki.server_key), "--tls-key needs --tls-cert");
  ExpectConfigError(Tls("", "", pki.ca), "--tls-client-ca needs --tls-cert and --tls-key");
}

TEST(ServerTlsConfigTest, ExpiredCertificateIsAStartUpError) {
  const Pki& pki = Pki::Get();
  std::this_thread::sleep_for(1100ms);  // its notAfter is its notBefore, to the second
  ExpectConfigError(Tls(pki.expired_cert, pki.expired_key),
                    "--tls-cert '" + pki.expired_cert + "': a certificate in the file has expired");
}

TEST(ServerTlsConfigTest, TransportDescription) {
  EXPECT_EQ(server::TransportDescription({}), "plaintext");
  EXPECT_EQ(server::TransportDescription(ServerTls(false)), "TLS");
  EXPECT_EQ(server::TransportDescription(ServerTls(true)),
            "mutual TLS (client certificates required)");
}

}  // namespace
}  // namespace densik
