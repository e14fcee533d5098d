// Files written so that a reader (or a restarted process) sees either the old file or the whole
// new one, never a part: a temporary file beside the target, fsync, rename, fsync of the folder.
// The density cache and the map store write this way.
#pragma once

#include <filesystem>
#include <initializer_list>
#include <string>
#include <string_view>

namespace densik::server {

/// The temporary file a writer of `path` in this process uses: `<path>.tmp.<pid>`.
std::filesystem::path TemporaryPathFor(const std::filesystem::path& path);

/// Writes `parts` one after the other as the file `path`, atomically. The folder must exist.
/// @throws std::runtime_error naming `what` and the file on an I/O error (the temporary file
///         is removed).
void WriteFileAtomically(const std::filesystem::path& path,
                         std::initializer_list<std::string_view> parts, std::string_view what);

/// Removes the temporary files in `dir` (`<name>.tmp.<pid>`, name starting with
/// `name_prefix`) that writers killed mid-write left behind: those whose process no longer
/// exists, and those older than an hour (a container's pid is reused by its next start; no
/// write takes that long). Those of live writers (another server sharing the folder) stay.
/// Best effort: errors are ignored. @return how many were removed.
int RemoveStaleTemporaries(const std::filesystem::path& dir, std::string_view name_prefix = {});

}  // namespace densik::server
