// icewatch bench daemon: icewatchd against icewatch-camsim over ONVIF + RTSP, one patrol per ice
// epoch of a scenario, the served area against the truth (issue 20; bench/daemon_season.h, the
// code daemon_bench --epochs runs too).
#include <cstdio>
#include <stdexcept>
#include <string>

#include "bench/daemon_season.h"
#include "tools/common/args.h"
#include "tools/icewatch/commands.h"

namespace icewatch::cli {

namespace {
constexpr const char* kUsage =
    "usage: icewatch bench daemon --scenario FILE [--epochs all|N|I-J|I,J] [--seeds N,M,...]\n"
    "                             [--fps N] [--json OUT] [--no-shore-pass]\n"
    "                             [--no-open-water-declaration] [--between-s S]\n"
    "  Starts icewatchd and icewatch-camsim (from the build's bin directory) and runs one patrol\n"
    "  per ice epoch of the scenario (all of them by default; N: the first N; I-J, I,J: 1-based),\n"
    "  restarting the daemon on one state directory between epochs as through a season.\n"
    "  Prints per epoch the served area, the truth, the error (m2 and % of the reservoir), the\n"
    "  served sigma, the coverage, the patrol time against its mechanical bound, the RSS during\n"
    "  the patrol, 3 s after it and between patrols (--between-s after it, default 16 s, once the\n"
    "  streams are paused), where the error lies (at the true edge, near it, far, on the shore\n"
    "  strip) and the sigma's parts; then a summary against issue 20's targets.\n"
    "  --seeds: one season per camera-noise seed (as bench accuracy --seeds); --fps: camsim's\n"
    "  RTSP rate (default 2). When the first epoch run is open water, it is declared so before\n"
    "  its patrol (POST /api/v1/references/open-water), as an installer does in autumn, and the\n"
    "  daemon records its open-water references; --no-open-water-declaration: not.\n";
}  // namespace

int RunBenchDaemon(const Argv& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage, stdout);
      return 0;
    }
  }
  bench::DaemonSeasonOptions options;
  try {
    options = bench::ParseDaemonSeasonArgs(args, "");
  } catch (const std::invalid_argument& e) {
    throw tools::UsageError(std::string("daemon ") + e.what());
  }
  const bench::DaemonSeasonReport report = bench::RunDaemonSeason(options, stdout);
  const bench::DaemonSeasonSummary s = bench::Summarise(report.rows);
  return s.accuracy_ok && s.sigma_ok && s.patrol_ok && s.rss_ok ? 0 : 1;
}

}  // namespace icewatch::cli
