// Returns from main while a thread of its own still hashes and draws random bytes with
// OpenSSL, as gRPC's threads do when a TLS handshake is in flight at exit. The first OpenSSL
// use of the process goes through densik's library entry point named by argv[1]. If that entry
// point let OpenSSL register its atexit clean-up, the exit handlers free the locks the thread
// takes: under TSan the process dies with SIGSEGV in CRYPTO_THREAD_read_lock (exit code 66),
// every run on this machine; see wire/include/densik/wire/openssl_init.h.
#include <openssl/evp.h>
#include <openssl/rand.h>

#include <atomic>
#include <cstdio>
#include <string_view>
#include <thread>

#include "densik/client.h"
#include "densik/map_digest.h"
#include "densik/wire/digest.h"
#include "tls.h"

namespace {

// Static, not on main's stack: the thread reads it after main has returned.
std::atomic<bool> g_thread_used_openssl{false};

void UseOpenSslForever() {
  unsigned char random[32];
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  for (;;) {
    RAND_bytes(random, sizeof random);
    EVP_Digest(random, sizeof random, digest, &size, EVP_sha256(), nullptr);
    g_thread_used_openssl.store(true, std::memory_order_release);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const std::string_view entry = argc == 2 ? argv[1] : "";
  if (entry == "map-digest") {
    densik::GridDigestHex(
        densik::OccupancyGrid(Eigen::Vector2d(0.0, 0.0), 0.1, 2, 2, {0, 1, 0, 0}));
  } else if (entry == "channel-credentials") {
    densik::MakeChannelCredentials(densik::TlsOptions{});
  } else if (entry == "server-credentials") {
    densik::server::MakeServerCredentials(densik::server::TlsConfig{});
  } else if (entry == "server-sha256") {
    densik::wire::Sha256 sha;
  } else {
    std::fprintf(stderr,
                 "usage: %s map-digest|channel-credentials|server-credentials|server-sha256\n",
                 argv[0]);
    return 2;
  }
  std::thread(UseOpenSslForever).detach();
  while (!g_thread_used_openssl.load(std::memory_order_acquire)) std::this_thread::yield();
  return 0;
}
