// The `tamar` command line: the only place that wires estimator, sim, scenes and hil together.
#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>

#include "commands.hpp"
#include "tamar/estimator/version.hpp"
#include "tamar/scenes/offscreen_context.hpp"

int main(int argc, char** argv) {
  tamar::scenes::configureRasteriserThreads();  // before any thread or OpenGL context exists
  // Logs (errors, warnings, progress) go to stderr: stdout carries data only (`tamar dump ... >
  // out.csv` must not get an error message in its CSV). spdlog's default sink is stdout.
  spdlog::set_default_logger(spdlog::stderr_color_mt("tamar"));
  CLI::App app{"Tamar: HIL simulator and structure-less monocular VO for a boat in an estuary"};
  app.require_subcommand(0, 1);
  bool show_version = false;
  app.add_flag("--version", show_version, "Print the version and exit");
  std::string log_level = "info";
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error, off")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error", "off"}));

  std::vector<tamar::tools::Command> commands = tamar::tools::allCommands();
  for (auto& c : commands) c.attach(app);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (show_version) {
    std::printf("tamar %s\n", tamar::version().c_str());
    return 0;
  }
  try {
    for (auto& c : commands)
      if (c.parsed()) return c.run();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
  std::fputs(app.help().c_str(), stdout);
  return 0;
}
