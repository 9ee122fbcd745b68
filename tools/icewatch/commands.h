// The icewatch CLI's subcommands. Each returns the process exit code: 0 ok, 1 failure,
// 2 bad input (the message on stderr names the argument). JSON goes to stdout.
#pragma once

#include <string>
#include <vector>

namespace icewatch::cli {

using Argv = std::vector<std::string>;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(const Argv& args);
};

// Explicit registry: add a line in commands.cc for each new subcommand.
const std::vector<Command>& AllCommands();

int RunVersion(const Argv& args);
int RunProbe(const Argv& args);  // drivers
int RunRange(const Argv& args);
int RunPitchSensitivity(const Argv& args);
int RunGeo(const Argv& args);
int RunMeasureImage(const Argv& args);
int RunCalibrate(const Argv& args);  // pipe
int RunBench(const Argv& args);      // pipe
int RunBenchDaemon(const Argv& args);  // bench daemon (issue 20; RunBench dispatches)
int RunCommission(const Argv& args);  // commission: over the network drivers

}  // namespace icewatch::cli
