// `tamar info`: build type, linked library versions, and live checks of runtime capabilities.
#include <mpi.h>
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "commands.hpp"
#include "tamar/estimator/version.hpp"
#include "tamar/hil/capabilities.hpp"
#include "tamar/scenes/offscreen_context.hpp"
#include "tamar/sim/versions.hpp"

#ifndef TAMAR_BUILD_TYPE
#define TAMAR_BUILD_TYPE "unknown"
#endif

namespace tamar::tools {
namespace {

struct Check {
  std::string name;
  bool available;
  std::string detail;
};

Check probeMpi() {
  char buf[MPI_MAX_LIBRARY_VERSION_STRING];
  int len = 0;
  // Allowed before MPI_Init: reads the library's version without starting a runtime.
  if (MPI_Get_library_version(buf, &len) != MPI_SUCCESS) return {"mpi", false, "MPI_Get_library_version failed"};
  std::string v(buf, static_cast<std::size_t>(len));
  if (const auto nl = v.find_first_of(",\n"); nl != std::string::npos) v.resize(nl);
  return {"mpi", true, v + " (MPI " + std::to_string(MPI_VERSION) + "." + std::to_string(MPI_SUBVERSION) + ")"};
}

int runInfo(bool as_json) {
  std::vector<Check> checks;
  {
    const auto gl = scenes::probeOffscreenRendering();
    checks.push_back({"offscreen_gl", gl.available, gl.detail});
  }
  checks.push_back(probeMpi());
  {
    const auto a = hil::probeAravis();
    checks.push_back({"aravis", a.available, a.detail});
    const auto g = hil::probeGpsd();
    checks.push_back({"gpsd_client", g.available, g.detail});
  }
  const std::string libs = estimatorLibraryVersions() + ", " + sim::simLibraryVersions() + ", VTK " +
                           scenes::vtkVersionString();
  if (as_json) {
    nlohmann::json j;
    j["version"] = version();
    j["build_type"] = TAMAR_BUILD_TYPE;
    j["libraries"] = libs;
    for (const auto& c : checks) j["capabilities"][c.name] = {{"available", c.available}, {"detail", c.detail}};
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("tamar %s (%s build)\n", version().c_str(), TAMAR_BUILD_TYPE);
  std::printf("libraries: %s\n", libs.c_str());
  std::printf("capabilities:\n");
  for (const auto& c : checks)
    std::printf("  %-13s %-13s %s\n", c.name.c_str(), c.available ? "available" : "NOT AVAILABLE", c.detail.c_str());
  return 0;
}

}  // namespace

Command infoCommand() {
  auto as_json = std::make_shared<bool>(false);
  Command c;
  c.add = [as_json](CLI::App& app) {
    auto* sub = app.add_subcommand("info", "Build type, library versions and live capability checks");
    sub->add_flag("--json", *as_json, "Print as JSON");
    return sub;
  };
  c.run = [as_json]() { return runInfo(*as_json); };
  return c;
}

}  // namespace tamar::tools
