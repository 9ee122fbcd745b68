// icewatchd: measures reservoir ice from two PTZ cameras on a schedule; REST API, SQLite history.
//   icewatchd --config F          run (systemd: Type=notify)
//   icewatchd --check-config F    validate F and exit 0 (valid) or 2 (every error listed)
//   icewatchd --version
#include <spdlog/pattern_formatter.h>
#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>

#include <malloc.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "daemon/config.h"
#include "daemon/runtime.h"
#include "daemon/signals.h"

namespace {

// "<N>" syslog priority prefix for journald's stdout stream (SyslogLevelPrefix=yes): without it
// every line lands at priority info and `journalctl -p err` misses the daemon's errors.
class JournalPriority final : public spdlog::custom_flag_formatter {
 public:
  void format(const spdlog::details::log_msg& msg, const std::tm& /*time*/,
              spdlog::memory_buf_t& dest) override {
    // trace, debug, info, warn, err, critical, off -> debug, debug, info, warning, err, crit, info
    static constexpr char kPriority[] = {'7', '7', '6', '4', '3', '2', '6'};
    const char prefix[] = {'<', kPriority[static_cast<int>(msg.level)], '>'};
    dest.append(prefix, prefix + sizeof prefix);
  }
  std::unique_ptr<custom_flag_formatter> clone() const override {
    return std::make_unique<JournalPriority>();
  }
};

// Errors before the logger exists (a bad command line or config), one journald record per line
// at priority err when journald reads the stream, so `journalctl -p err` shows why it stopped.
void PrintStartupError(const std::string& text) {
  const bool journal = std::getenv("JOURNAL_STREAM") != nullptr;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::fprintf(stderr, "%s%.*s\n", journal ? "<3>" : "", static_cast<int>(end - start),
                 text.data() + start);
    start = end + 1;
  }
}

int Usage() {
  std::fprintf(stderr, "usage: icewatchd --config FILE | --check-config FILE | --version\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace icewatch::daemon;
  std::string config_path;
  bool check_only = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (a == "--version") {
      std::printf("icewatchd %s\n", ICEWATCH_VERSION);
      return 0;
    } else if (a == "--help" || a == "-h") {
      std::printf(
          "usage: icewatchd --config FILE | --check-config FILE | --version\n"
          "  --config FILE        run the daemon (README.md, docs/api.md)\n"
          "  --check-config FILE  parse and validate FILE, print ok or every error, exit\n"
          "  --version            print the version\n");
      return 0;
    } else if ((a == "--config" || a == "--check-config") && i + 1 < argc) {
      check_only = a == "--check-config";
      config_path = argv[++i];
    } else {
      PrintStartupError("icewatchd: unknown or incomplete argument '" + a + "'");
      return Usage();
    }
  }
  if (config_path.empty()) return Usage();

  // Two heaps instead of one per thread (13 threads): the frames and masks freed by one thread
  // and reused by another stay in fewer, less fragmented heaps that malloc_trim can empty.
  mallopt(M_ARENA_MAX, 2);
  // Buffers of 256 KiB and more (1080p frames of 6 MB, masks of 2 MB, the soft masks and the
  // map's rasters) each in their own mapping, returned to the system when freed. glibc's default
  // threshold rises to the largest block freed (up to 32 MB), after which every frame and mask
  // comes from the heaps: a patrol's short-lived frames then leave holes between its masks that
  // stay resident until the next trim (bench/ACCURACY_NOTES.md finding 31).
  mallopt(M_MMAP_THRESHOLD, 256 * 1024);

  Config config;
  try {
    config = LoadConfig(config_path);
  } catch (const ConfigError& e) {
    PrintStartupError(std::string("icewatchd: invalid config: ") + e.what());
    return 2;
  }
  if (check_only) {
    std::printf("%s: ok (%zu cameras, %zu patrols)\n", config_path.c_str(), config.cameras.size(),
                config.patrols.size());
    return 0;
  }

  // stderr only: journald takes it from there; no colours, no timestamps of our own under systemd.
  auto logger = spdlog::stderr_logger_mt("icewatchd");
  if (std::getenv("JOURNAL_STREAM") != nullptr) {
    auto formatter = std::make_unique<spdlog::pattern_formatter>();
    formatter->add_flag<JournalPriority>('*').set_pattern("%*[%l] %v");
    logger->set_formatter(std::move(formatter));
  }
  spdlog::set_default_logger(logger);
  spdlog::set_level(spdlog::level::from_str(config.log_level));
  spdlog::flush_on(spdlog::level::info);
  InstallSignalHandlers();
  spdlog::info("icewatchd {} starting with {}", ICEWATCH_VERSION, config_path);
  try {
    Runtime runtime(std::move(config), config_path);
    return runtime.Run();
  } catch (const std::exception& e) {
    spdlog::critical("cannot start: {}", e.what());
    return 1;
  }
}
