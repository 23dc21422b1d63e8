#include "atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <iterator>
#include <system_error>
#include <thread>

namespace tamar::tools {
namespace {

/// A name no other writer (process or thread) uses at the same time, beside `final_path`.
std::filesystem::path temporaryPathFor(const std::filesystem::path& final_path) {
  static std::atomic<std::uint64_t> counter{0};
  const auto tid = std::hash<std::thread::id>{}(std::this_thread::get_id());
  char suffix[96];
  std::snprintf(suffix, sizeof suffix, ".tmp.%ld.%zx.%llu", static_cast<long>(::getpid()), tid,
                static_cast<unsigned long long>(counter++));
  std::string name = final_path.filename().string();
  name.insert(name.begin(), '.');
  name.append(suffix);
  return final_path.parent_path() / name;
}

}  // namespace

bool writeFileAtomically(const std::filesystem::path& path, const std::function<bool(std::ofstream&)>& write,
                         std::string* why) {
  const auto tmp = temporaryPathFor(path);
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f || !write(f) || !f.flush()) {
      *why = "cannot write " + tmp.string();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    *why = "cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message();
    std::filesystem::remove(tmp, ec);
    return false;
  }
  return true;
}

std::string readWholeFile(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return {};
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

}  // namespace tamar::tools
