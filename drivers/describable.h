// Optional extra interface a driver implements so `icewatch probe` can show what it found.
#pragma once

#include <nlohmann/json.hpp>

namespace icewatch::drivers {

class Describable {
 public:
  virtual ~Describable() = default;
  // Device information, profiles, position spaces... whatever the driver learned on Connect().
  virtual nlohmann::json Describe() const = 0;
};

}  // namespace icewatch::drivers
