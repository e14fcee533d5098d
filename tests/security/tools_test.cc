// The TLS flags of the binaries: densik-server with --tls-cert/--tls-key/--tls-client-ca (its
// start-up log and its start-up errors), and densik-cli, densik-loadtest, densik-health-probe
// and densik-bench-client with --tls-ca/--tls-cert/--tls-key against it.
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <string>

#include "../common/server_process.h"
#include "pki.h"

namespace densik {
namespace {

using namespace std::chrono_literals;
using testing::Pki;
using testing::RunCommand;
using testing::ServerProcess;

const std::string kData = DENSIK_TEST_DATA_DIR;

std::filesystem::path LogPath(const std::string& name) {
  std::filesystem::create_directories(DENSIK_TEST_LOG_DIR);
  return std::filesystem::path(DENSIK_TEST_LOG_DIR) / (name + ".log");
}

std::vector<std::string> ServerArgs(std::vector<std::string> tls) {
  std::vector<std::string> args = {"--listen", "127.0.0.1:0", "--metrics",          "", "--threads",
                                   "2",        "--cache-dir", DENSIK_TEST_CACHE_DIR};
  args.insert(args.end(), tls.begin(), tls.end());
  return args;
}

// A command bounded in time (coreutils timeout), its stderr kept in the output.
std::string Bounded(const std::string& command) { return "timeout 60 " + command + " 2>&1"; }

class MutualTlsToolsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const Pki& pki = Pki::Get();
    // A log per test case: ctest runs the cases in parallel, and a shared log would let one
    // read the SERVING port of another's server (whose certificates it does not trust).
    const std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();
    server_ = std::make_unique<ServerProcess>(DENSIK_SERVER_BINARY, LogPath("mtls-server-" + name),
                                              SIGTERM);
    server_->SpawnWithArgs(ServerArgs(
        {"--tls-cert", pki.server_cert, "--tls-key", pki.server_key, "--tls-client-ca", pki.ca}));
    ASSERT_TRUE(server_->WaitServing()) << server_->Log();
  }

  std::string ClientTls() const {
    const Pki& pki = Pki::Get();
    return " --tls-ca " + pki.ca + " --tls-cert " + pki.client_cert + " --tls-key " +
           pki.client_key;
  }
  std::string Cli(const std::string& global, const std::string& command) const {
    return Bounded(std::string(DENSIK_CLI) + " --server " + server_->address() + " --timeout 5" +
                   global + " " + command);
  }

  std::unique_ptr<ServerProcess> server_;
};

TEST_F(MutualTlsToolsTest, StartUpLogSaysMutualTls) {
  const std::string log = server_->Log();
  EXPECT_NE(log.find("mutual TLS (client certificates required)), health NOT_SERVING"),
            std::string::npos)
      << log;
  EXPECT_NE(log.find("SERVING on port " + std::to_string(server_->port()) + " after"),
            std::string::npos);
  EXPECT_NE(log.find(": mutual TLS (client certificates required); gRPC"), std::string::npos)
      << log;
}

TEST_F(MutualTlsToolsTest, CliWithClientCertificateSolves) {
  const auto solve = RunCommand(Cli(ClientTls(), "--json solve --x 10 --y 3 --theta 0.5"));
  EXPECT_EQ(solve.exit_code, 0) << solve.out;
  EXPECT_NE(solve.out.find("\"outcome\": \"CONVERGED\""), std::string::npos) << solve.out;
  const auto health = RunCommand(Cli(ClientTls(), "health"));
  EXPECT_EQ(health.exit_code, 0) << health.out;
  const auto put = RunCommand(Cli(ClientTls(), "put-map " + kData + "/bench/map_1000.yaml"));
  EXPECT_EQ(put.exit_code, 0) << put.out;
}

TEST_F(MutualTlsToolsTest, CliWithoutTheRightFlagsFails) {
  const Pki& pki = Pki::Get();
  const std::string solve = "solve --x 10 --y 3 --theta 0.5";
  // Plaintext, TLS without a client certificate, a certificate of another CA: unavailable (3).
  const auto plaintext = RunCommand(Cli("", solve));
  EXPECT_EQ(plaintext.exit_code, 3) << plaintext.out;
  EXPECT_EQ(plaintext.out.find("outcome"), std::string::npos) << plaintext.out;
  const auto no_certificate = RunCommand(Cli(" --tls-ca " + pki.ca, solve));
  EXPECT_EQ(no_certificate.exit_code, 3) << no_certificate.out;
  const auto rogue = RunCommand(Cli(" --tls-ca " + pki.ca + " --tls-cert " + pki.rogue_client_cert +
                                        " --tls-key " + pki.rogue_client_key,
                                    solve));
  EXPECT_EQ(rogue.exit_code, 3) << rogue.out;
  // Not trusting the server's CA.
  const auto untrusted = RunCommand(Cli(" --tls-ca " + pki.other_ca + " --tls-cert " +
                                            pki.client_cert + " --tls-key " + pki.client_key,
                                        solve));
  EXPECT_EQ(untrusted.exit_code, 3) << untrusted.out;
  // A missing file is a local error (1) naming the flag; a certificate without key, usage (2).
  const auto missing = RunCommand(Cli(" --tls-ca " + pki.Path("nope.pem"), solve));
  EXPECT_EQ(missing.exit_code, 1) << missing.out;
  EXPECT_NE(missing.out.find("--tls-ca: cannot read '" + pki.Path("nope.pem") + "'"),
            std::string::npos)
      << missing.out;
  const auto no_key =
      RunCommand(Cli(" --tls-ca " + pki.ca + " --tls-cert " + pki.client_cert, solve));
  EXPECT_EQ(no_key.exit_code, 2) << no_key.out;
}

TEST_F(MutualTlsToolsTest, HealthProbeLoadtestAndBenchClient) {
  const std::string address = server_->address();
  const auto probe = RunCommand(Bounded(std::string(DENSIK_HEALTH_PROBE) + " --server " + address +
                                        " --timeout 10" + ClientTls()));
  EXPECT_EQ(probe.exit_code, 0) << probe.out;
  const auto refused = RunCommand(
      Bounded(std::string(DENSIK_HEALTH_PROBE) + " --server " + address + " --timeout 1"));
  EXPECT_EQ(refused.exit_code, 1) << refused.out;

  const auto load =
      RunCommand(Bounded(std::string(DENSIK_LOADTEST) + " --server " + address +
                         " --method solve --requests 50 --concurrency 2 --quiet" + ClientTls()));
  EXPECT_EQ(load.exit_code, 0) << load.out;
  const auto load_plain = RunCommand(Bounded(std::string(DENSIK_LOADTEST) + " --server " + address +
                                             " --requests 5 --timeout 2 --quiet"));
  EXPECT_EQ(load_plain.exit_code, 3) << load_plain.out;

  const auto bench =
      RunCommand(Bounded(std::string(DENSIK_BENCH_CLIENT) + " --server " + address + " --maps " +
                         kData + "/bench/map_1000.yaml --targets " + kData +
                         "/bench/targets.csv --limit 5 --variants ABC" + ClientTls()));
  EXPECT_EQ(bench.exit_code, 0) << bench.out;
}

TEST(TlsToolsTest, TlsServerWithoutClientCaTakesAnyTlsClient) {
  const Pki& pki = Pki::Get();
  ServerProcess server(DENSIK_SERVER_BINARY, LogPath("tls-server"), SIGTERM);
  server.SpawnWithArgs(ServerArgs({"--tls-cert", pki.server_cert, "--tls-key", pki.server_key}));
  ASSERT_TRUE(server.WaitServing()) << server.Log();
  EXPECT_NE(server.Log().find("(port " + std::to_string(server.port()) + ", TLS)"),
            std::string::npos)
      << server.Log();
  const std::string cli =
      std::string(DENSIK_CLI) + " --server " + server.address() + " --timeout 5 ";
  const auto ok =
      RunCommand(Bounded(cli + "--tls-ca " + pki.ca + " solve --x 10 --y 3 --theta 0.5"));
  EXPECT_EQ(ok.exit_code, 0) << ok.out;
  const auto plain = RunCommand(Bounded(cli + "solve --x 10 --y 3 --theta 0.5"));
  EXPECT_NE(plain.exit_code, 0) << plain.out;
  // A client certificate is not asked for, and does no harm.
  const auto with_cert =
      RunCommand(Bounded(cli + "--tls-ca " + pki.ca + " --tls-cert " + pki.client_cert +
                         " --tls-key " + pki.client_key + " health"));
  EXPECT_EQ(with_cert.exit_code, 0) << with_cert.out;
}

TEST(TlsToolsTest, ServerStartUpErrorsNameTheFlagAndExitNonZero) {
  const Pki& pki = Pki::Get();
  struct Case {
    std::vector<std::string> tls;
    std::string message;
  };
  const std::vector<Case> cases = {
      {{"--tls-cert", pki.Path("missing.pem"), "--tls-key", pki.server_key},
       "--tls-cert '" + pki.Path("missing.pem") + "': cannot read: No such file or directory"},
      {{"--tls-cert", pki.server_cert, "--tls-key", pki.client_key},
       "--tls-key '" + pki.client_key + "': does not match the certificate of --tls-cert"},
      {{"--tls-cert", pki.server_cert}, "--tls-cert needs --tls-key"},
      {{"--tls-cert", pki.server_cert, "--tls-key", pki.server_key, "--tls-client-ca",
        pki.server_key},
       "--tls-client-ca '" + pki.server_key + "': no PEM certificate"},
  };
  int index = 0;
  for (const Case& c : cases) {
    ServerProcess server(DENSIK_SERVER_BINARY, LogPath("bad-tls-" + std::to_string(index++)),
                         SIGTERM);
    server.SpawnWithArgs(ServerArgs(c.tls));
    EXPECT_EQ(server.WaitExit(), 1) << server.Log();
    EXPECT_NE(server.Log().find(c.message), std::string::npos) << server.Log();
    EXPECT_EQ(server.Log().find("listening on"), std::string::npos) << server.Log();
  }
}

}  // namespace
}  // namespace densik
