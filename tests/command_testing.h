// Runs a shell command in a test and collects its exit code and output (stdout and whatever the
// command line redirects into it, e.g. "2>&1").
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace icewatch::testing {

struct CommandResult {
  int exit_code = -1;  // -1: the command did not start or did not exit normally
  std::string output;
};

inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = popen(command.c_str(), "r");
  if (p == nullptr) return r;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace icewatch::testing
