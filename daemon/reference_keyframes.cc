#include "daemon/reference_keyframes.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace icewatch::daemon {

namespace {

std::vector<unsigned char> Png(const cv::Mat& m) {
  std::vector<unsigned char> out;
  // Level 3: a grey 1080p frame in ~40 ms, within 10 % of the smallest file.
  if (!cv::imencode(".png", m, out, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw std::runtime_error("reference keyframe: PNG encoding failed");
  }
  return out;
}

cv::Mat Decode(const std::vector<unsigned char>& blob, const ReferenceRecord& r,
               const char* what) {
  cv::Mat m;
  if (!blob.empty()) m = cv::imdecode(blob, cv::IMREAD_GRAYSCALE);
  if (m.empty()) {
    throw std::invalid_argument("reference keyframe of station '" + r.station + "', camera '" +
                                r.camera_id + "': its " + what + " (" +
                                std::to_string(blob.size()) + " bytes) is not an image");
  }
  return m;
}

}  // namespace

void ReferencePolicy::Check() const {
  auto fail = [](const std::string& m) { throw std::invalid_argument("ReferencePolicy." + m); };
  if (!(refresh_quality >= 0.0 && refresh_quality <= 1.0)) fail("refresh_quality: must be in [0, 1]");
  if (refresh_patrols < 1) fail("refresh_patrols: must be >= 1");
  if (!(max_pose_change_deg > 0.0)) fail("max_pose_change_deg: must be > 0");
  if (!(max_zoom_change >= 0.0)) fail("max_zoom_change: must be >= 0");
}

ReferenceRecord ReferenceFromKeyframe(const measure::KeyframeStore::Keyframe& key,
                                      const std::string& station, const std::string& camera_id,
                                      Clock::time_point time, const drivers::PtzPosition& reported,
                                      const std::string& calibration) {
  if (key.gray.empty() || key.gray.type() != CV_8U || key.land_mask.size() != key.gray.size()) {
    throw std::invalid_argument("reference keyframe of station '" + station + "', camera '" +
                                camera_id + "': needs a CV_8U frame and a land mask of its size");
  }
  ReferenceRecord r;
  r.station = station;
  r.camera_id = camera_id;
  r.time = time;
  r.image = Png(key.gray);
  cv::Mat land = key.land_mask;
  if (land.type() != CV_8U) land.convertTo(land, CV_8U);
  r.land = Png(land);
  r.reported = reported;
  r.azimuth_deg = key.pointing.azimuth_deg;
  r.depression_deg = key.pointing.depression_deg;
  r.roll_deg = key.pointing.roll_deg;
  if (key.reported_pointing) {
    r.reported_azimuth_deg = key.reported_pointing->azimuth_deg;
    r.reported_depression_deg = key.reported_pointing->depression_deg;
    r.reported_roll_deg = key.reported_pointing->roll_deg;
  }
  r.fx = key.intrinsics.fx;
  r.fy = key.intrinsics.fy;
  r.cx = key.intrinsics.cx;
  r.cy = key.intrinsics.cy;
  r.absolute_depression_sigma_deg = key.absolute_depression_sigma_deg;
  r.quality = 1.0;
  r.poor_patrols = 0;
  r.calibration = calibration;
  return r;
}

measure::KeyframeStore::Keyframe KeyframeFromReference(const ReferenceRecord& r) {
  measure::KeyframeStore::Keyframe key;
  key.gray = Decode(r.image, r, "frame");
  key.land_mask = Decode(r.land, r, "land mask");
  if (key.land_mask.size() != key.gray.size()) {
    throw std::invalid_argument("reference keyframe of station '" + r.station + "', camera '" +
                                r.camera_id + "': land mask size differs from the frame's");
  }
  key.pointing = {r.azimuth_deg, r.depression_deg, r.roll_deg};
  if (r.reported_azimuth_deg && r.reported_depression_deg && r.reported_roll_deg) {
    key.reported_pointing =
        measure::Pointing{*r.reported_azimuth_deg, *r.reported_depression_deg, *r.reported_roll_deg};
  }
  key.intrinsics = {r.fx, r.fy, r.cx, r.cy};
  key.absolute_depression_sigma_deg = r.absolute_depression_sigma_deg;
  return key;
}

bool ReferenceMatches(const ReferenceRecord& r, const drivers::PtzPosition& reported,
                      const std::string& calibration,
                      const ReferencePolicy& policy, std::string* why) {
  auto no = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  if (r.calibration != calibration) return no("built with another calibration");
  return PoseMatches(r.reported, reported, policy, why);
}

bool PoseMatches(const drivers::PtzPosition& stored, const drivers::PtzPosition& reported,
                 const ReferencePolicy& policy, std::string* why) {
  auto no = [&](const std::string& reason) {
    if (why != nullptr) *why = reason;
    return false;
  };
  const double dpan = std::remainder(reported.pan_deg - stored.pan_deg, 360.0);
  const double dtilt = reported.tilt_deg - stored.tilt_deg;
  if (std::abs(dpan) > policy.max_pose_change_deg || std::abs(dtilt) > policy.max_pose_change_deg) {
    return no("the station's pose moved by " + std::to_string(dpan) + " / " +
              std::to_string(dtilt) + " deg");
  }
  if (std::abs(reported.zoom - stored.zoom) > policy.max_zoom_change) {
    return no("the station's zoom changed");
  }
  return true;
}

std::optional<ReferenceRecord> ReferenceBook::Find(const std::string& station,
                                                   const std::string& camera_id) {
  if (store_ != nullptr) {
    try {
      return store_->Reference(station, camera_id);
    } catch (const StoreError& e) {
      spdlog::error("station {} [{}]: reference keyframe not read: {}", station, camera_id,
                    e.what());
      return std::nullopt;
    }
  }
  std::lock_guard lock(mutex_);
  auto it = memory_.find({station, camera_id});
  if (it == memory_.end()) return std::nullopt;
  return it->second;
}

void ReferenceBook::Put(const ReferenceRecord& r) {
  if (store_ != nullptr) {
    try {
      store_->PutReference(r);
    } catch (const StoreError& e) {
      spdlog::error("station {} [{}]: reference keyframe not stored: {}", r.station, r.camera_id,
                    e.what());
    }
    return;
  }
  std::lock_guard lock(mutex_);
  memory_[{r.station, r.camera_id}] = r;
}

void ReferenceBook::UpdateQuality(const std::string& station, const std::string& camera_id,
                                  double quality, int poor_patrols) {
  if (store_ != nullptr) {
    try {
      store_->UpdateReferenceQuality(station, camera_id, quality, poor_patrols);
    } catch (const StoreError& e) {
      spdlog::error("station {} [{}]: reference quality not stored: {}", station, camera_id,
                    e.what());
    }
    return;
  }
  std::lock_guard lock(mutex_);
  auto it = memory_.find({station, camera_id});
  if (it == memory_.end()) return;
  it->second.quality = quality;
  it->second.poor_patrols = poor_patrols;
}

std::vector<ReferenceRecord> ReferenceBook::List() {
  if (store_ != nullptr) return store_->ReferenceList();
  std::lock_guard lock(mutex_);
  std::vector<ReferenceRecord> out;
  for (const auto& [k, r] : memory_) {
    ReferenceRecord m = r;
    m.image.clear();
    m.land.clear();
    out.push_back(std::move(m));
  }
  return out;
}

int ReferenceBook::ClearMemory() {
  std::lock_guard lock(mutex_);
  const int n = static_cast<int>(memory_.size());
  memory_.clear();
  return n;
}

// ---- open-water appearance references ----

std::string AppearanceStatsToJson(const measure::SurfaceStats& s) {
  return nlohmann::json{{"pixels", s.pixels}, {"l", s.l}, {"l_spread", s.l_spread},
                        {"a", s.a},           {"b", s.b}, {"texture", s.texture}}
      .dump();
}

measure::SurfaceStats AppearanceStatsFromJson(const AppearanceRecord& r) {
  const std::string where = "open-water reference of station '" + r.station + "', camera '" +
                            r.camera_id + "': stats_json";
  const nlohmann::json j = nlohmann::json::parse(r.stats_json, nullptr, false);
  if (!j.is_object()) throw std::invalid_argument(where + ": not a JSON object");
  auto num = [&](const char* field) {
    auto it = j.find(field);
    if (it == j.end() || !it->is_number()) {
      throw std::invalid_argument(where + "." + field + ": missing or not a number");
    }
    return it->get<double>();
  };
  measure::SurfaceStats s;
  const double pixels = num("pixels");
  if (!(pixels >= 1.0)) throw std::invalid_argument(where + ".pixels: must be >= 1");
  s.pixels = static_cast<long>(pixels);
  s.l = num("l");
  s.l_spread = num("l_spread");
  s.a = num("a");
  s.b = num("b");
  s.texture = num("texture");
  return s;
}

measure::AppearanceReference AppearanceReferenceOf(const AppearanceRecord& r) {
  measure::AppearanceReference ref;
  ref.open_water = AppearanceStatsFromJson(r);
  ref.frames = r.frames;
  return ref;
}

std::vector<AppearanceRecord> AppearanceBook::List() {
  if (store_ == nullptr) return {};
  try {
    return store_->AppearanceList();
  } catch (const StoreError& e) {
    spdlog::error("open-water references not read: {}", e.what());
    return {};
  }
}

std::optional<OpenWaterDeclaration> AppearanceBook::Active(Clock::time_point now) {
  if (store_ == nullptr) return std::nullopt;
  try {
    return store_->ActiveOpenWater(now);
  } catch (const StoreError& e) {
    spdlog::error("open-water declaration not read: {}", e.what());
    return std::nullopt;
  }
}

bool AppearanceBook::Record(std::int64_t declaration_id, Clock::time_point now,
                            const std::vector<AppearanceRecord>& references) {
  if (store_ == nullptr) return false;
  try {
    return store_->PutOpenWaterPatrol(declaration_id, now, references);
  } catch (const StoreError& e) {
    spdlog::error("open-water references not stored: {}", e.what());
    return false;
  }
}

std::optional<std::pair<std::int64_t, std::string>> AppearanceBook::RunningPatrol() {
  if (store_ == nullptr) return std::nullopt;
  try {
    return store_->RunningPatrolRun();
  } catch (const StoreError& e) {
    spdlog::error("running patrol run not read: {}", e.what());
    return std::nullopt;
  }
}

}  // namespace icewatch::daemon
