// Runs a command line and captures its stdout and exit code (tests of the built tools).
#pragma once

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace densik::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;
};

/// Runs `command` through the shell; stderr goes to the test's stderr.
inline CommandResult RunCommand(const std::string& command) {
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0)
    result.out.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace densik::testing
