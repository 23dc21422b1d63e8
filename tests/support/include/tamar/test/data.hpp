// Where tests find the shared real sensor data: $TAMAR_DATA, else ../shared/data beside the
// project root. Tests that need it call TAMAR_REQUIRE_DATA and are skipped, with the reason,
// where it is absent (as in a user's fresh clone).
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>

namespace tamar::test {

/// The data folder, or nullopt when neither $TAMAR_DATA nor ../shared/data exists.
std::optional<std::filesystem::path> dataDir();

/// `dataDir()/relative` when it exists.
std::optional<std::filesystem::path> dataPath(const std::string& relative);

/// The project source root (for scenario files, docs).
std::filesystem::path sourceDir();

/// The build's bin folder (for running the `tamar` executable in tests).
std::filesystem::path binDir();

}  // namespace tamar::test

/// Skips the current test with a clear message when `relative` is not in the data folder;
/// otherwise declares `var` as its full path.
#define TAMAR_REQUIRE_DATA(var, relative)                                                       \
  const auto var##_opt = ::tamar::test::dataPath(relative);                                     \
  if (!var##_opt) {                                                                             \
    GTEST_SKIP() << "shared data '" << (relative)                                               \
                 << "' not found (set TAMAR_DATA or place ../shared/data beside the project)"; \
  }                                                                                             \
  const std::filesystem::path var = *var##_opt
