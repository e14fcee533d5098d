// OpenSSL without its exit handler, in every process that uses densik's channels, server
// credentials or digests (client library, server and tools alike).
//
// OpenSSL's first initialization in a process registers an atexit handler (OPENSSL_cleanup)
// that frees its global locks and tables when main returns. gRPC's threads outlive main: a
// subchannel's reconnect timer can start a TLS handshake on an event-engine thread while the
// exit handlers run, and that handshake then takes a freed lock (seen: SIGSEGV in
// CRYPTO_THREAD_write_lock under RAND_priv_bytes_ex, in densik-cli after a mutual-TLS server
// had refused its handshake; grpc/grpc#38539). gRPC's own fix (grpc/grpc#42608) initializes
// OpenSSL with OPENSSL_INIT_NO_ATEXIT, which leaves the clean-up to the end of the process;
// this does the same for gRPC 1.51. The first initialization in a process decides, so it runs
// before each of densik's OpenSSL uses (channel and server credentials, digests); after the
// first call it is a pthread_once check.
#pragma once

#include <openssl/crypto.h>

namespace densik::wire {

inline void InitOpenSslWithoutExitHandler() {
  OPENSSL_init_crypto(OPENSSL_INIT_NO_ATEXIT, nullptr);
}

}  // namespace densik::wire
