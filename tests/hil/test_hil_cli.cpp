// The bench commands as a user runs them: `tamar dump` on a raw SiIMU02 file with faults, and
// `tamar replay` on a real EuRoC folder, twice, for identical output.
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "tamar/hil/emitters.hpp"
#include "tamar/test/data.hpp"

namespace tamar::hil {
namespace {

namespace fs = std::filesystem;

std::string run(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return out;
  std::array<char, 4096> buf{};
  std::size_t n = 0;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  EXPECT_EQ(::pclose(p), 0) << cmd;
  return out;
}

std::string slurp(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(HilCli, DumpImuFileCountsGoodCorruptAndDropped) {
  const fs::path dir = fs::temp_directory_path() / ("tamar-test-hil-cli-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::vector<wire::Siimu02Message> msgs(300);
  for (std::size_t i = 0; i < msgs.size(); ++i) msgs[i].count = static_cast<std::uint16_t>(i);
  Siimu02FaultOptions faults;
  faults.garbage_probability = 0.1;
  faults.corrupt_probability = 0.05;
  faults.drop_probability = 0.05;
  faults.seed = 77;
  Siimu02EmitLog log;
  {
    std::ofstream f(dir / "imu.bin", std::ios::binary);
    for (const auto& c : siimu02Schedule(msgs, 0, faults, &log))
      f.write(reinterpret_cast<const char*>(c.bytes.data()), static_cast<std::streamsize>(c.bytes.size()));
  }
  const std::string tamar = (tamar::test::binDir() / "tamar").string();
  const std::string csv = run(tamar + " dump imu file:" + (dir / "imu.bin").string() + " 2>" + (dir / "err.txt").string());
  std::size_t lines = 0;
  for (char ch : csv) lines += ch == '\n';
  EXPECT_EQ(lines, log.good.size() + 1);  // header + one row per good message
  const std::string err = slurp(dir / "err.txt");
  EXPECT_NE(err.find("good " + std::to_string(log.good.size())), std::string::npos) << err;
  EXPECT_NE(err.find("corrupt " + std::to_string(log.corrupted)), std::string::npos) << err;
  EXPECT_NE(err.find("dropped " + std::to_string(log.dropped)), std::string::npos) << err;
  fs::remove_all(dir);
}

TEST(HilCli, ReplayOfARealEurocFolderIsDeterministic) {
  TAMAR_REQUIRE_DATA(euroc, "euroc-micro-static");
  const std::string tamar = (tamar::test::binDir() / "tamar").string();
  const fs::path out = fs::temp_directory_path() / ("tamar-test-hil-replay-" + std::to_string(::getpid()));
  const std::string a = run(tamar + " replay " + euroc.string() + " --out " + (out / "a").string() + " 2>/dev/null");
  const std::string b = run(tamar + " replay " + euroc.string() + " --out " + (out / "b").string() + " 2>/dev/null");
  EXPECT_NE(a.find("\"frames\": 95"), std::string::npos) << a;
  EXPECT_EQ(slurp(out / "a/trajectory.tum"), slurp(out / "b/trajectory.tum"));
  EXPECT_EQ(slurp(out / "a/metrics.json"), slurp(out / "b/metrics.json"));
  fs::remove_all(out);
}

}  // namespace
}  // namespace tamar::hil
