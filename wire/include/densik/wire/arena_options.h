// Protobuf arena settings shared by the server's per-call messages (server/service.h) and the
// client library's asynchronous answers (client/src/client.cc).
#pragma once

#include <google/protobuf/arena.h>

#include <cstddef>

namespace densik::wire {

/// Largest arena block: below glibc's default mmap threshold (128 KiB, which a client keeps)
/// and the one densik-server sets (server/main.cc). Larger blocks would be mapped and unmapped
/// with every batch, each page faulted in afresh.
inline constexpr size_t kMaxArenaBlockBytes = 64 * 1024;

/// Options of an arena that first fills `initial_block` (nullptr: none) and then grows from
/// `start_block_bytes` up to kMaxArenaBlockBytes per block.
inline google::protobuf::ArenaOptions MessageArenaOptions(size_t start_block_bytes,
                                                          char* initial_block = nullptr,
                                                          size_t initial_block_bytes = 0) {
  google::protobuf::ArenaOptions options;
  options.initial_block = initial_block;
  options.initial_block_size = initial_block != nullptr ? initial_block_bytes : 0;
  options.start_block_size = start_block_bytes;
  options.max_block_size = kMaxArenaBlockBytes;
  return options;
}

}  // namespace densik::wire
