// Each OpenSSL entry point of densik's libraries initializes OpenSSL without its atexit
// clean-up, so that gRPC threads that still use OpenSSL while main returns find its locks
// intact (densik/wire/openssl_init.h). The probe returns from main while a thread of its own
// uses OpenSSL; with the clean-up registered, TSan's build (scripts/test.sh stage 3) sees it
// die every run. The other builds run the same checks, with less chance of catching a crash.
#include <gtest/gtest.h>

#include <string>

#include "run_command.h"

namespace densik::testing {
namespace {

TEST(OpenSslExit, MainReturnsWhileAnotherThreadUsesOpenSsl) {
  for (const char* entry :
       {"map-digest", "channel-credentials", "server-credentials", "server-sha256"}) {
    for (int run = 0; run < 3; ++run) {
      const CommandResult r = RunCommand(std::string(DENSIK_OPENSSL_EXIT_PROBE) + " " + entry);
      EXPECT_EQ(r.exit_code, 0) << entry << ", run " << run;
    }
  }
}

TEST(OpenSslExit, ProbeRejectsAnUnknownEntryPoint) {
  EXPECT_EQ(RunCommand(std::string(DENSIK_OPENSSL_EXIT_PROBE) + " nothing 2>/dev/null").exit_code,
            2);
}

}  // namespace
}  // namespace densik::testing
