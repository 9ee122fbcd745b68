// Reads JSON values with their paths and collects every problem, so --check-config can report
// all errors at once (each naming the JSON path, the value found and what was expected).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace icewatch::daemon {

struct ConfigIssue {
  std::string path;      // "$.cameras[0].url"
  std::string value;     // the offending value, compact JSON ("<missing>" if absent)
  std::string expected;  // what would have been accepted

  std::string ToString() const;  // "$.cameras[0].url: got 42, expected a string"
};

class JsonChecker {
 public:
  using Json = nlohmann::json;
  explicit JsonChecker(std::vector<ConfigIssue>* issues) : issues_(issues) {}

  void Add(const std::string& path, const std::string& value, const std::string& expected);
  void Add(const std::string& path, const Json& value, const std::string& expected);

  // The member `key` of obj or nullptr; an issue if required and absent.
  const Json* Member(const Json& obj, const std::string& path, const std::string& key,
                     bool required);
  // Typed members; nullopt (and an issue) if present with the wrong type or out of range.
  std::optional<double> Number(const Json& obj, const std::string& path, const std::string& key,
                               bool required, double min, double max);
  std::optional<long> Integer(const Json& obj, const std::string& path, const std::string& key,
                              bool required, long min, long max);
  std::optional<std::string> String(const Json& obj, const std::string& path,
                                    const std::string& key, bool required,
                                    bool allow_empty = false);
  std::optional<std::string> OneOf(const Json& obj, const std::string& path, const std::string& key,
                                   bool required, const std::set<std::string>& allowed);
  std::optional<bool> Bool(const Json& obj, const std::string& path, const std::string& key,
                           bool required);
  // An object member (required: issue if absent); nullptr if absent or not an object.
  const Json* Object(const Json& obj, const std::string& path, const std::string& key,
                     bool required);
  const Json* Array(const Json& obj, const std::string& path, const std::string& key, bool required,
                    size_t min_size = 0);
  // Parses [x, y] / [x, y, z] arrays of numbers.
  std::optional<std::vector<double>> NumberArray(const Json& value, const std::string& path,
                                                 size_t size);

  // Unknown keys are errors (typos must not pass silently); keys starting with '_' are comments.
  void RejectUnknown(const Json& obj, const std::string& path, const std::set<std::string>& known);
  // From now on RejectUnknown also records every key it would accept, as a path with array
  // indices written "[]" ("$.cameras[].timeouts.frozen_s"): what the parser accepts, for the
  // test that the example config documents every key.
  void RecordKnownKeys(std::set<std::string>* known_keys) { known_keys_ = known_keys; }

  bool ok() const { return issues_->empty(); }

 private:
  std::vector<ConfigIssue>* issues_;
  std::set<std::string>* known_keys_ = nullptr;
};

std::string Join(const std::string& path, const std::string& key);
std::string Join(const std::string& path, size_t index);
// "$.cameras[1].lens" -> "$.cameras[].lens".
std::string WithoutIndices(const std::string& path);

}  // namespace icewatch::daemon
