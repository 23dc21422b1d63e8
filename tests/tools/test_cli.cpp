// Runs the built `tamar` executable as a user would.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "tamar/test/process.hpp"

namespace {

using tamar::test::runTamar;

TEST(Cli, VersionPrintsProjectVersion) {
  const auto r = runTamar("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("tamar ", 0), 0u) << r.output;
}

TEST(Cli, InfoReportsOffscreenGlWithoutDisplay) {
  const auto r = runTamar("info --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_TRUE(j.contains("capabilities")) << r.output;
  for (const char* cap : {"offscreen_gl", "mpi", "aravis", "gpsd_client"}) {
    ASSERT_TRUE(j["capabilities"].contains(cap)) << cap;
    EXPECT_FALSE(j["capabilities"][cap]["detail"].get<std::string>().empty()) << cap;
  }
  // This machine (and CI) has Mesa's OSMesa: the live render must succeed with no DISPLAY.
  EXPECT_TRUE(j["capabilities"]["offscreen_gl"]["available"].get<bool>()) << r.output;
  EXPECT_TRUE(j["capabilities"]["mpi"]["available"].get<bool>()) << r.output;
}

TEST(Cli, UnknownSubcommandFailsWithMessage) {
  const auto r = runTamar("frobnicate");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_FALSE(r.output.empty());
}

}  // namespace
