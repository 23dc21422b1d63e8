#include <gtest/gtest.h>

#include <cstdlib>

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
