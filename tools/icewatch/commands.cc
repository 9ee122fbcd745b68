#include "tools/icewatch/commands.h"

namespace icewatch::cli {

const std::vector<Command>& AllCommands() {
  static const std::vector<Command> commands = {
      {"version", "print the version", RunVersion},
  };
  return commands;
}

}  // namespace icewatch::cli
