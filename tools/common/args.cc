#include "tools/common/args.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>

namespace icewatch::tools {

Args::Args(const std::vector<std::string>& argv, const std::set<std::string>& flags) {
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a.rfind("--", 0) != 0 || a.size() == 2) {
      positional_.push_back(a);
      continue;
    }
    std::string name = a.substr(2);
    if (auto eq = name.find('='); eq != std::string::npos) {
      values_[name.substr(0, eq)] = name.substr(eq + 1);
      continue;
    }
    if (name == "help" || flags.count(name)) {
      values_[name] = "";
      continue;
    }
    if (i + 1 >= argv.size()) throw UsageError("--" + name + ": missing value");
    values_[name] = argv[++i];
  }
}

bool Args::Has(const std::string& name) const { return values_.count(name) > 0; }

std::string Args::Str(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) throw UsageError("--" + name + ": required argument missing");
  return it->second;
}

std::string Args::Str(const std::string& name, const std::string& fallback) const {
  auto it = values_.find(name);
  return it == values_.end() ? fallback : it->second;
}

std::optional<std::string> Args::OptStr(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

namespace {
double ParseNumber(const std::string& name, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE ||
      !std::isfinite(value)) {
    throw UsageError("--" + name + ": expected a number, got '" + text + "'");
  }
  return value;
}
}  // namespace

double Args::Num(const std::string& name) const { return ParseNumber(name, Str(name)); }

double Args::Num(const std::string& name, double fallback) const {
  auto v = OptStr(name);
  return v ? ParseNumber(name, *v) : fallback;
}

std::optional<double> Args::OptNum(const std::string& name) const {
  auto v = OptStr(name);
  if (!v) return std::nullopt;
  return ParseNumber(name, *v);
}

long Args::Int(const std::string& name, long fallback) const {
  auto v = OptStr(name);
  if (!v) return fallback;
  double d = ParseNumber(name, *v);
  if (d != std::floor(d)) throw UsageError("--" + name + ": expected an integer, got '" + *v + "'");
  return static_cast<long>(d);
}

void Args::RejectUnknown(const std::set<std::string>& known) const {
  for (const auto& [name, value] : values_) {
    if (name != "help" && !known.count(name)) throw UsageError("--" + name + ": unknown argument");
  }
}

}  // namespace icewatch::tools
