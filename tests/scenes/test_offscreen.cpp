#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <string>
#include <thread>

#include "tamar/scenes/offscreen_context.hpp"

namespace tamar::scenes {
namespace {

TEST(Offscreen, RendersWithNoDisplay) {
  unsetenv("DISPLAY");
  unsetenv("WAYLAND_DISPLAY");
  const auto check = probeOffscreenRendering();
  EXPECT_TRUE(check.available) << check.detail;
  EXPECT_NE(check.detail.find("OSMesa"), std::string::npos) << check.detail;
}

TEST(Offscreen, RejectsAbsurdSizes) {
  EXPECT_THROW(OffscreenContext(0, 10), std::invalid_argument);
  EXPECT_THROW(OffscreenContext(10, 100000), std::invalid_argument);
}

}  // namespace
}  // namespace tamar::scenes

TEST(Offscreen, RasteriserThreadsAreOneMoreThanTheCoresUnlessTheUserSetThem) {
  // The only caller in this process: the first calls see the environment as a user left it.
  const char* before = std::getenv("LP_NUM_THREADS");
  const std::string saved = before ? before : "";
  ::setenv("LP_NUM_THREADS", "5", 1);
  EXPECT_EQ(tamar::scenes::configureRasteriserThreads(), "5") << "the user's setting is kept";
  EXPECT_EQ(tamar::scenes::configureRasteriserThreads(1), "5") << "even against a count asked for";
  EXPECT_EQ(std::string(std::getenv("LP_NUM_THREADS")), "5");
  ::unsetenv("LP_NUM_THREADS");
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  EXPECT_EQ(tamar::scenes::configureRasteriserThreads(), std::to_string(cores + 1));
  ASSERT_NE(std::getenv("LP_NUM_THREADS"), nullptr);
  EXPECT_EQ(std::string(std::getenv("LP_NUM_THREADS")), std::to_string(cores + 1));
  EXPECT_EQ(tamar::scenes::configureRasteriserThreads(1), "1") << "its own earlier value is replaced";
  EXPECT_EQ(std::string(std::getenv("LP_NUM_THREADS")), "1");
  if (before) ::setenv("LP_NUM_THREADS", saved.c_str(), 1);
  else ::unsetenv("LP_NUM_THREADS");
}
