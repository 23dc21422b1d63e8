// Each `tamar` subcommand registers its options on the CLI11 app and runs when parsed.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <vector>

namespace tamar::tools {

struct Command {
  /// Adds the subcommand and its options to `app`; returns the CLI11 subcommand.
  std::function<CLI::App*(CLI::App&)> add;
  /// Runs the command after parsing; returns the process exit code.
  std::function<int()> run;
  CLI::App* sub = nullptr;

  void attach(CLI::App& app) { sub = add(app); }
  bool parsed() const { return sub != nullptr && sub->parsed(); }
};

Command infoCommand();
Command evalCommand();
Command runCommand();
Command monteCarloCommand();
Command dumpCommand();
Command emitCommand();
Command hilCommand();
Command replayCommand();
Command renderCommand();

/// Every subcommand, in help order.
std::vector<Command> allCommands();

}  // namespace tamar::tools
