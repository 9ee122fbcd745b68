#include "tools/icewatch/commands.h"

namespace icewatch::cli {

const std::vector<Command>& AllCommands() {
  static const std::vector<Command> commands = {
      {"version", "print the version", RunVersion},
      {"probe", "connect to a camera and report what the daemon would use", RunProbe},
      {"range", "monocular (mono) or stereo (stereo) ranging formulas", RunRange},
      {"pitch-sensitivity", "monocular range vs depression: CSV and PNG", RunPitchSensitivity},
      {"geo", "WGS84 <-> ENU conversions and RTK baselines", RunGeo},
      {"measure-image", "segment ice/water in one image: JSON, mask, overlay", RunMeasureImage},
      {"calibrate", "per-camera calibration from GCPs (LM): parameters, residuals", RunCalibrate},
      {"commission", "calibrate a site's cameras over their drivers: sweep, markers, LM",
       RunCommission},
      {"bench", "accuracy|speed benchmarks with the simulated cameras", RunBench},
  };
  return commands;
}

}  // namespace icewatch::cli
