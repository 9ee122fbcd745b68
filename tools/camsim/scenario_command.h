// `icewatch-camsim scenario --random --seed N --out FILE`: writes a generated site
// (sim/site_generator.h), loads it back with sim::LoadScenario and prints its summary as JSON.
#pragma once

#include <string>
#include <vector>

namespace icewatch::tools {

// args: the arguments after "scenario". Returns the exit code: 0 ok, 2 bad arguments (message
// on stderr naming them), 1 other failures (a file that cannot be written, a site that does
// not load back).
int RunScenarioCommand(const std::vector<std::string>& args);

}  // namespace icewatch::tools
