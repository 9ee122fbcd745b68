#include "daemon/config_check.h"

#include <cmath>

namespace icewatch::daemon {

namespace {
std::string Compact(const nlohmann::json& value) {
  std::string s = value.dump();
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}
const char* TypeName(const nlohmann::json& value) { return value.type_name(); }
}  // namespace

std::string ConfigIssue::ToString() const {
  return path + ": got " + value + ", expected " + expected;
}

std::string Join(const std::string& path, const std::string& key) { return path + "." + key; }
std::string Join(const std::string& path, size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

void JsonChecker::Add(const std::string& path, const std::string& value,
                      const std::string& expected) {
  issues_->push_back({path, value, expected});
}

void JsonChecker::Add(const std::string& path, const Json& value, const std::string& expected) {
  Add(path, Compact(value), expected);
}

const nlohmann::json* JsonChecker::Member(const Json& obj, const std::string& path,
                                          const std::string& key, bool required) {
  if (!obj.is_object()) return nullptr;
  auto it = obj.find(key);
  if (it == obj.end()) {
    if (required) Add(Join(path, key), std::string("<missing>"), "a value (required key)");
    return nullptr;
  }
  return &*it;
}

std::optional<double> JsonChecker::Number(const Json& obj, const std::string& path,
                                          const std::string& key, bool required, double min,
                                          double max) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return std::nullopt;
  // Appended, not "[" + ...: GCC 12 warns -Wrestrict on a literal + std::string temporary.
  std::string range = "[";
  range += Compact(Json(min)) + ", " + Compact(Json(max)) + "]";
  if (!v->is_number()) {
    Add(Join(path, key), *v, std::string("a number in ") + range + " (not a " + TypeName(*v) + ")");
    return std::nullopt;
  }
  double x = v->get<double>();
  if (!std::isfinite(x) || x < min || x > max) {
    Add(Join(path, key), *v, "a number in " + range);
    return std::nullopt;
  }
  return x;
}

std::optional<long> JsonChecker::Integer(const Json& obj, const std::string& path,
                                         const std::string& key, bool required, long min,
                                         long max) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return std::nullopt;
  std::string range = "[";
  range += std::to_string(min) + ", " + std::to_string(max) + "]";
  if (!v->is_number_integer()) {
    Add(Join(path, key), *v, "an integer in " + range);
    return std::nullopt;
  }
  long x = v->get<long>();
  if (x < min || x > max) {
    Add(Join(path, key), *v, "an integer in " + range);
    return std::nullopt;
  }
  return x;
}

std::optional<std::string> JsonChecker::String(const Json& obj, const std::string& path,
                                               const std::string& key, bool required,
                                               bool allow_empty) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return std::nullopt;
  if (!v->is_string() || (!allow_empty && v->get<std::string>().empty())) {
    Add(Join(path, key), *v, "a non-empty string");
    return std::nullopt;
  }
  return v->get<std::string>();
}

std::optional<std::string> JsonChecker::OneOf(const Json& obj, const std::string& path,
                                              const std::string& key, bool required,
                                              const std::set<std::string>& allowed) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return std::nullopt;
  if (v->is_string() && allowed.count(v->get<std::string>()) != 0) return v->get<std::string>();
  std::string list;
  for (const auto& a : allowed) {
    if (!list.empty()) list += ", ";
    list += '"';
    list += a;
    list += '"';
  }
  Add(Join(path, key), *v, "one of " + list);
  return std::nullopt;
}

std::optional<bool> JsonChecker::Bool(const Json& obj, const std::string& path,
                                      const std::string& key, bool required) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return std::nullopt;
  if (!v->is_boolean()) {
    Add(Join(path, key), *v, "true or false");
    return std::nullopt;
  }
  return v->get<bool>();
}

const nlohmann::json* JsonChecker::Object(const Json& obj, const std::string& path,
                                          const std::string& key, bool required) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return nullptr;
  if (!v->is_object()) {
    Add(Join(path, key), *v, "an object");
    return nullptr;
  }
  return v;
}

const nlohmann::json* JsonChecker::Array(const Json& obj, const std::string& path,
                                         const std::string& key, bool required, size_t min_size) {
  const Json* v = Member(obj, path, key, required);
  if (v == nullptr) return nullptr;
  if (!v->is_array() || v->size() < min_size) {
    Add(Join(path, key), *v, "an array with at least " + std::to_string(min_size) + " element(s)");
    return nullptr;
  }
  return v;
}

std::optional<std::vector<double>> JsonChecker::NumberArray(const Json& value,
                                                            const std::string& path, size_t size) {
  bool good = value.is_array() && value.size() == size;
  std::vector<double> out;
  if (good) {
    for (const auto& x : value) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) {
        good = false;
        break;
      }
      out.push_back(x.get<double>());
    }
  }
  if (!good) {
    Add(path, value, "an array of " + std::to_string(size) + " finite numbers");
    return std::nullopt;
  }
  return out;
}

std::string WithoutIndices(const std::string& path) {
  std::string out;
  bool in_index = false;
  for (char ch : path) {
    if (ch == '[') {
      in_index = true;
      out += ch;
    } else if (ch == ']') {
      in_index = false;
      out += ch;
    } else if (!in_index) {
      out += ch;
    }
  }
  return out;
}

void JsonChecker::RejectUnknown(const Json& obj, const std::string& path,
                                const std::set<std::string>& known) {
  if (known_keys_ != nullptr) {
    for (const auto& k : known) known_keys_->insert(WithoutIndices(Join(path, k)));
  }
  if (!obj.is_object()) return;
  for (auto it = obj.begin(); it != obj.end(); ++it) {
    if (!it.key().empty() && it.key()[0] == '_') continue;
    if (known.count(it.key()) == 0) {
      std::string list;
      for (const auto& k : known) {
        if (!list.empty()) list += ", ";
        list += k;
      }
      Add(Join(path, it.key()), it.value(), "no such key (known keys: " + list + ")");
    }
  }
}

}  // namespace icewatch::daemon
