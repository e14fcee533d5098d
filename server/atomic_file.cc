#include "atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <stdexcept>
#include <system_error>

namespace densik::server {

namespace {

constexpr std::string_view kTemporaryInfix = ".tmp.";
constexpr auto kAbandonedAfter = std::chrono::hours(1);

[[noreturn]] void ThrowErrno(std::string_view what, const std::string& action,
                             const std::filesystem::path& path) {
  throw std::runtime_error(std::string(what) + ": " + action + " " + path.string() + ": " +
                           std::strerror(errno));
}

// The pid of a temporary file's name (`...tmp.<digits>`), or 0.
long WriterPid(const std::string& name) {
  const size_t at = name.rfind(kTemporaryInfix);
  if (at == std::string::npos) return 0;
  const std::string digits = name.substr(at + kTemporaryInfix.size());
  if (digits.empty() || digits.size() > 9 ||
      digits.find_first_not_of("0123456789") != std::string::npos) {
    return 0;
  }
  return std::strtol(digits.c_str(), nullptr, 10);
}

bool Abandoned(const std::filesystem::path& path, long pid) {
  if (pid != ::getpid() && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) return true;
  std::error_code ec;
  const auto written = std::filesystem::last_write_time(path, ec);
  return !ec && std::filesystem::file_time_type::clock::now() - written > kAbandonedAfter;
}

}  // namespace

std::filesystem::path TemporaryPathFor(const std::filesystem::path& path) {
  return path.string() + std::string(kTemporaryInfix) + std::to_string(::getpid());
}

void WriteFileAtomically(const std::filesystem::path& path,
                         std::initializer_list<std::string_view> parts, std::string_view what) {
  const std::filesystem::path temp = TemporaryPathFor(path);
  const int fd = ::open(temp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) ThrowErrno(what, "cannot create", temp);
  for (std::string_view part : parts) {
    const char* data = part.data();
    size_t size = part.size();
    while (size > 0) {
      const ssize_t n = ::write(fd, data, size);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int saved = errno;
        ::close(fd);
        ::unlink(temp.c_str());
        errno = saved;
        ThrowErrno(what, "cannot write", temp);
      }
      data += n;
      size -= static_cast<size_t>(n);
    }
  }
  const bool synced = ::fsync(fd) == 0;
  const bool closed = ::close(fd) == 0;
  if (!synced || !closed) {
    const int saved = errno;
    ::unlink(temp.c_str());
    errno = saved;
    ThrowErrno(what, "cannot sync", temp);
  }
  if (::rename(temp.c_str(), path.c_str()) != 0) {
    const int saved = errno;
    ::unlink(temp.c_str());
    errno = saved;
    ThrowErrno(what, "cannot rename onto", path);
  }
  // Make the rename itself durable.
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
  const int dir_fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

int RemoveStaleTemporaries(const std::filesystem::path& dir, std::string_view name_prefix) {
  int removed = 0;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (!name.starts_with(name_prefix)) continue;
    const long pid = WriterPid(name);
    if (pid <= 0 || !Abandoned(entry.path(), pid)) continue;
    if (std::filesystem::remove(entry.path(), ec)) ++removed;
  }
  return removed;
}

}  // namespace densik::server
