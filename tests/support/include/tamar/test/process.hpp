// Runs the built `tamar` executable as a user would, with no display.
#pragma once

#include <string>

namespace tamar::test {

struct ProcessResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `build/bin/tamar <args>` with DISPLAY unset; blocks until it exits.
ProcessResult runTamar(const std::string& args);

/// A run with stdout and stderr apart, under a time limit (a hang is a failure, not a stall).
struct SplitResult {
  int exit_code = -1;    ///< 124: killed by the time limit
  bool signaled = false;  ///< ended by a signal (a crash)
  std::string out, err;
};
/// Runs `build/bin/tamar <args>` (through /bin/sh: quote as a shell would) for at most `limit_s`.
SplitResult runTamarSplit(const std::string& args, int limit_s = 60);

/// Reads a whole file; empty string when it cannot be read.
std::string readFile(const std::string& path);

}  // namespace tamar::test
