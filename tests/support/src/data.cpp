#include "tamar/test/data.hpp"

#include <cstdlib>

#ifndef TAMAR_SOURCE_DIR
#error "TAMAR_SOURCE_DIR must be defined by the build"
#endif
#ifndef TAMAR_BIN_DIR
#error "TAMAR_BIN_DIR must be defined by the build"
#endif

namespace tamar::test {

std::optional<std::filesystem::path> dataDir() {
  if (const char* env = std::getenv("TAMAR_DATA"); env != nullptr && *env != '\0') {
    if (std::filesystem::is_directory(env)) return std::filesystem::path(env);
    return std::nullopt;
  }
  const auto p = sourceDir().parent_path() / "shared" / "data";
  if (std::filesystem::is_directory(p)) return p;
  return std::nullopt;
}

std::optional<std::filesystem::path> dataPath(const std::string& relative) {
  const auto d = dataDir();
  if (!d) return std::nullopt;
  auto p = *d / relative;
  if (!std::filesystem::exists(p)) return std::nullopt;
  return p;
}

std::filesystem::path sourceDir() { return std::filesystem::path(TAMAR_SOURCE_DIR); }
std::filesystem::path binDir() { return std::filesystem::path(TAMAR_BIN_DIR); }

}  // namespace tamar::test
