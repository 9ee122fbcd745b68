// `icewatch-camsim render`: one frame of a scenario camera at a REPORTED pose, with the truth
// mask and the true pointing used (printed as JSON on stdout).
#pragma once

#include <string>
#include <vector>

namespace icewatch::tools {

// args: the arguments after "render". Returns the exit code: 0 ok, 2 bad arguments or scenario
// (message on stderr naming them), 1 other failures (e.g. an image that cannot be written).
int RunRenderCommand(const std::vector<std::string>& args);

}  // namespace icewatch::tools
