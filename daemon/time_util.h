// UTC ISO 8601 formatting/parsing for the database and the API (DESIGN.md section 2).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>

namespace icewatch::daemon {

using Clock = std::chrono::system_clock;

// "2026-12-05T10:00:00.250Z" (milliseconds).
std::string FormatIso(Clock::time_point t);
// Accepts "YYYY-MM-DDTHH:MM:SS[.fff]Z" (also "+00:00"); nullopt otherwise.
std::optional<Clock::time_point> ParseIso(const std::string& text);
std::int64_t ToUnixMs(Clock::time_point t);
Clock::time_point FromUnixMs(std::int64_t ms);

}  // namespace icewatch::daemon
