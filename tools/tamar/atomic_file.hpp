// Files that readers see whole or not at all: written to a temporary name in the same folder,
// then renamed over the final one (rename(2) is atomic within a file system). Shared by the
// frame cache and the study checkpoints, which other processes (MPI ranks, a later --resume)
// read while or after this one writes.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace tamar::tools {

/// Writes `path` atomically: `write` fills the temporary file, which is then renamed to `path`.
/// False with `why` set (and no temporary left behind) when anything fails.
bool writeFileAtomically(const std::filesystem::path& path, const std::function<bool(std::ofstream&)>& write,
                         std::string* why);

/// The whole file, or an empty string when it cannot be read.
std::string readWholeFile(const std::filesystem::path& path);

}  // namespace tamar::tools
