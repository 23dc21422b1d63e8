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

/// Reads a whole file; empty string when it cannot be read.
std::string readFile(const std::string& path);

}  // namespace tamar::test
