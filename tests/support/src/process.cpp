#include "tamar/test/process.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "tamar/test/data.hpp"

namespace tamar::test {

ProcessResult runTamar(const std::string& args) {
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + (binDir() / "tamar").string() + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) out += buf.data();
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

SplitResult runTamarSplit(const std::string& args, int limit_s) {
  static int n = 0;
  const std::string err_path = "/tmp/tamar-test-stderr-" + std::to_string(::getpid()) + "-" + std::to_string(n++);
  // `timeout` reports a hang as 124; a signal inside shows as 128 + signo from the shell.
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY timeout -s KILL " + std::to_string(limit_s) + " " +
                          (binDir() / "tamar").string() + " " + args + " 2>" + err_path;
  SplitResult r;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return r;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), static_cast<int>(buf.size()), p) != nullptr) r.out += buf.data();
  const int rc = pclose(p);
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  r.signaled = WIFSIGNALED(rc) || (r.exit_code > 128 && r.exit_code < 160) || r.exit_code == 137;
  r.err = readFile(err_path);
  std::remove(err_path.c_str());
  return r;
}

std::string readFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

}  // namespace tamar::test
