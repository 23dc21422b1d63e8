#include "study_checkpoints.hpp"

#include <cstdio>
#include <fstream>
#include <set>
#include <vector>

#include "atomic_file.hpp"
#include "frame_cache.hpp"

namespace tamar::tools {

std::filesystem::path checkpointPath(const std::filesystem::path& study_out, int run) {
  char name[32];
  std::snprintf(name, sizeof name, "run_%05d.json", run);
  return study_out / "checkpoints" / name;
}

std::string executableFingerprint() {
  const std::string bytes = readWholeFile("/proc/self/exe");
  if (bytes.empty()) return {};
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes.data(), bytes.size())));
  return hex;
}

bool writeCheckpoint(const std::filesystem::path& study_out, const nlohmann::json& identity, const StudyRun& run,
                     std::string* why) {
  const auto path = checkpointPath(study_out, run.run);
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (ec) {
    *why = "cannot create " + path.parent_path().string() + ": " + ec.message();
    return false;
  }
  const std::string text = nlohmann::json{{"study", identity}, {"run", toJson(run)}}.dump() + "\n";
  return writeFileAtomically(path, [&](std::ofstream& f) { return static_cast<bool>(f << text); }, why);
}

std::string identityDifference(const nlohmann::json& have, const nlohmann::json& want) {
  std::set<std::string> keys;
  for (const auto& j : {have, want})
    if (j.is_object())
      for (const auto& [k, v] : j.items()) keys.insert(k);
  std::string out;
  for (const auto& k : keys) {
    const bool same = have.is_object() && want.is_object() && have.contains(k) && want.contains(k) && have[k] == want[k];
    if (!same) out += (out.empty() ? "" : ", ") + k;
  }
  if (out.empty() && have != want) out = "(not an object)";
  return out;
}

Checkpoint readCheckpoint(const std::filesystem::path& study_out, const nlohmann::json& identity, int run,
                          std::uint64_t seed) {
  Checkpoint c;
  const auto path = checkpointPath(study_out, run);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return c;
  auto corrupt = [&](const std::string& why) {
    c.state = Checkpoint::State::kCorrupt;
    c.detail = why;
    return c;
  };
  const std::string text = readWholeFile(path);
  if (text.empty()) return corrupt("empty or unreadable");
  const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object() || !j.contains("study") || !j.contains("run"))
    return corrupt("not a study checkpoint (truncated or edited?)");
  if (const std::string diff = identityDifference(j["study"], identity); !diff.empty()) {
    c.state = Checkpoint::State::kOtherStudy;
    c.detail = diff;
    return c;
  }
  try {
    c.run = studyRunFromJson(j["run"]);
  } catch (const std::exception& e) {
    return corrupt(std::string("its run does not parse: ") + e.what());
  }
  if (c.run.run != run || c.run.seed != seed) return corrupt("it holds run " + std::to_string(c.run.run) + ", seed " +
                                                             std::to_string(c.run.seed));
  c.state = Checkpoint::State::kLoaded;
  return c;
}

}  // namespace tamar::tools
