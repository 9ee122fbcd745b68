// icewatch: the command-line tool (ranging, geo, probe, measure-image, calibrate, bench ...).
#include <cstdio>
#include <exception>
#include <string>

#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

int RunVersion(const Argv& /*args*/) {
  std::printf("icewatch %s\n", ICEWATCH_VERSION);
  return 0;
}

namespace {
void PrintUsage() {
  std::fprintf(stderr, "usage: icewatch <command> [options]   (icewatch <command> --help)\n\n");
  for (const auto& c : AllCommands()) std::fprintf(stderr, "  %-18s %s\n", c.name, c.summary);
}
}  // namespace

}  // namespace icewatch::cli

int main(int argc, char** argv) {
  using namespace icewatch::cli;
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    PrintUsage();
    return argc < 2 ? 2 : 0;
  }
  const std::string name = argv[1];
  if (name == "--version") return RunVersion({});
  Argv args(argv + 2, argv + argc);
  for (const auto& c : AllCommands()) {
    if (name != c.name) continue;
    try {
      return c.run(args);
    } catch (const icewatch::tools::UsageError& e) {
      std::fprintf(stderr, "icewatch %s: %s\n", c.name, e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "icewatch %s: error: %s\n", c.name, e.what());
      return 1;
    }
  }
  std::fprintf(stderr, "icewatch: unknown command '%s'\n", name.c_str());
  PrintUsage();
  return 2;
}
