#include "drivers/dahua/dahua_parse.h"

#include <algorithm>
#include <cctype>

namespace icewatch::drivers::dahua {

using xml::ParseError;

namespace {
std::string_view Trim(std::string_view s) {
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.front()))) s.remove_prefix(1);
  while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.remove_suffix(1);
  return s;
}

std::optional<double> Find(const std::map<std::string, std::string>& kv,
                           std::initializer_list<const char*> keys, const char* what) {
  for (const char* key : keys) {
    auto it = kv.find(key);
    if (it == kv.end()) continue;
    const auto value = xml::ToNumber(it->second);
    if (!value) {
      throw ParseError(std::string("ptz.cgi getStatus: ") + what + " '" + it->second.substr(0, 40) +
                       "' is not a number");
    }
    return value;
  }
  return std::nullopt;
}
}  // namespace

std::map<std::string, std::string> ParseKeyValues(std::string_view body) {
  std::map<std::string, std::string> out;
  int line_number = 0;
  while (!body.empty()) {
    const auto end = body.find('\n');
    std::string_view line = Trim(body.substr(0, end));
    body = end == std::string_view::npos ? std::string_view() : body.substr(end + 1);
    ++line_number;
    if (line.empty()) continue;
    const auto eq = line.find('=');
    if (eq == std::string_view::npos || eq == 0) {
      throw ParseError("Dahua reply line " + std::to_string(line_number) + ": '" +
                       std::string(line.substr(0, 60)) + "' is not key=value");
    }
    out[std::string(Trim(line.substr(0, eq)))] = std::string(Trim(line.substr(eq + 1)));
  }
  return out;
}

DahuaStatus ParseDahuaStatus(std::string_view body) {
  const auto kv = ParseKeyValues(body);
  DahuaStatus s;
  const auto pan = Find(kv, {"status.Postion[0]", "status.Position[0]"}, "pan");
  const auto tilt = Find(kv, {"status.Postion[1]", "status.Position[1]"}, "tilt");
  if (!pan || !tilt) {
    throw ParseError("ptz.cgi getStatus: no status.Postion[0]/[1] (pan/tilt) in the reply");
  }
  s.pan_deg = *pan;
  s.tilt_deg = *tilt;
  s.zoom = Find(kv, {"status.Postion[2]", "status.Position[2]", "status.ZoomValue"}, "zoom");
  if (auto it = kv.find("status.MoveStatus"); it != kv.end()) s.move_status = it->second;
  return s;
}

std::vector<DahuaPreset> ParseDahuaPresets(std::string_view body) {
  const auto kv = ParseKeyValues(body);
  std::map<int, DahuaPreset> by_slot;
  for (const auto& [key, value] : kv) {
    if (key.rfind("presets[", 0) != 0) continue;
    const auto close = key.find(']');
    if (close == std::string::npos) continue;
    const auto slot = xml::ToNumber(key.substr(8, close - 8));
    if (!slot || *slot < 0 || *slot > 100000) {
      throw ParseError("getPresets: bad preset slot in key '" + key.substr(0, 40) + "'");
    }
    const std::string field = key.substr(close + 1);
    DahuaPreset& p = by_slot[static_cast<int>(*slot)];
    if (field == ".Index")
      p.index = value;
    else if (field == ".Name")
      p.name = value;
  }
  std::vector<DahuaPreset> out;
  for (const auto& [slot, p] : by_slot) {
    if (p.index.empty()) {
      throw ParseError("getPresets: presets[" + std::to_string(slot) + "] has no Index");
    }
    out.push_back(p);
  }
  return out;
}

void ParseDahuaOk(std::string_view body) {
  const std::string_view t = Trim(body);
  if (t == "OK" || t.rfind("OK\r", 0) == 0 || t.rfind("OK\n", 0) == 0) return;
  std::string reason(t.substr(0, 100));
  std::replace(reason.begin(), reason.end(), '\n', ' ');
  std::replace(reason.begin(), reason.end(), '\r', ' ');
  throw ParseError("Dahua reply is not OK: '" + reason + "'");
}

}  // namespace icewatch::drivers::dahua
