#include "commands.hpp"

namespace tamar::tools {

std::vector<Command> allCommands() {
  std::vector<Command> out;
  out.push_back(infoCommand());
  out.push_back(runCommand());
  out.push_back(monteCarloCommand());
  out.push_back(evalCommand());
  out.push_back(hilCommand());
  out.push_back(replayCommand());
  out.push_back(renderCommand());
  out.push_back(emitCommand());
  out.push_back(dumpCommand());
  return out;
}

}  // namespace tamar::tools
