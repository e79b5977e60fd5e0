#pragma once
// Running the `mocap` command line (or any shell command) from the end-to-end tests, as a
// user would: its exit status and everything it printed.

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace mocap::test {

struct CommandResult {
  int status = -1;     // exit status; -1 when killed by a signal
  std::string output;  // stdout + stderr
};

// `command` through the shell, stdin from /dev/null, stderr folded into the output.
inline CommandResult RunCommand(const std::string& command) {
  const std::string cmd = command + " 2>&1 < /dev/null";
  CommandResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.output.append(buf.data(), n);
  const int status = pclose(p);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// build/bin/mocap, or $MOCAP_BIN/mocap (ctest sets it).
inline std::string MocapBinary() {
  const char* bin = std::getenv("MOCAP_BIN");
  return std::string(bin ? bin : "build/bin") + "/mocap";
}

inline CommandResult Mocap(const std::string& args) {
  return RunCommand(MocapBinary() + " " + args);
}

}  // namespace mocap::test
