// A small command-line parser shared by icewatch's subcommands: --name value pairs and flags.
// Errors name the argument; subcommands exit 2 on UsageError (bad input).
#pragma once

#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace icewatch::tools {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Args {
 public:
  // flags: names that take no value (e.g. "json", "exact"). Any other --name takes one value.
  Args(const std::vector<std::string>& argv, const std::set<std::string>& flags);

  bool Has(const std::string& name) const;
  bool Flag(const std::string& name) const { return Has(name); }
  bool HelpRequested() const { return Has("help"); }

  std::string Str(const std::string& name) const;  // required
  std::string Str(const std::string& name, const std::string& fallback) const;
  std::optional<std::string> OptStr(const std::string& name) const;
  double Num(const std::string& name) const;  // required, finite
  double Num(const std::string& name, double fallback) const;
  std::optional<double> OptNum(const std::string& name) const;
  long Int(const std::string& name, long fallback) const;

  const std::vector<std::string>& positional() const { return positional_; }
  // Throws UsageError naming the first argument not in known (call after reading all).
  void RejectUnknown(const std::set<std::string>& known) const;

 private:
  std::map<std::string, std::string> values_;
  std::vector<std::string> positional_;
};

}  // namespace icewatch::tools
