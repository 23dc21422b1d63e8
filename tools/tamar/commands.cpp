#include "commands.hpp"

namespace tamar::tools {

std::vector<Command> allCommands() {
  std::vector<Command> out;
  out.push_back(infoCommand());
  return out;
}

}  // namespace tamar::tools
