// Runs the built `tamar` executable as a user would.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "tamar/test/data.hpp"

namespace {

struct RunResult {
  int exit_code;
  std::string out;
};

RunResult runTamar(const std::string& args) {
  const std::string cmd = "env -u DISPLAY -u WAYLAND_DISPLAY " + (tamar::test::binDir() / "tamar").string() + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return {-1, "popen failed"};
  std::string out;
  std::array<char, 4096> buf{};
  while (std::fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

TEST(Cli, VersionPrintsProjectVersion) {
  const auto r = runTamar("--version");
  EXPECT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("tamar ", 0), 0u) << r.out;
}

TEST(Cli, InfoReportsOffscreenGlWithoutDisplay) {
  const auto r = runTamar("info --json");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_TRUE(j.contains("capabilities")) << r.out;
  for (const char* cap : {"offscreen_gl", "mpi", "aravis", "gpsd_client"}) {
    ASSERT_TRUE(j["capabilities"].contains(cap)) << cap;
    EXPECT_FALSE(j["capabilities"][cap]["detail"].get<std::string>().empty()) << cap;
  }
  // This machine (and CI) has Mesa's OSMesa: the live render must succeed with no DISPLAY.
  EXPECT_TRUE(j["capabilities"]["offscreen_gl"]["available"].get<bool>()) << r.out;
  EXPECT_TRUE(j["capabilities"]["mpi"]["available"].get<bool>()) << r.out;
}

TEST(Cli, UnknownSubcommandFailsWithMessage) {
  const auto r = runTamar("frobnicate");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(r.out.empty());
}

}  // namespace
