// What icewatchd keeps per station and camera: the reference keyframes (issue 20) and the
// open-water appearance references (issue 18, below).
//
// The reference keyframes, as the benchmark's
// pipeline uses them (measure/station_pipeline.h: BuildKeyframe, ProcessStation): built from the
// first patrol whose frame fits the surveyed shoreline (or shows GCP markers), refreshed when the
// station's frames stop registering well to it (snow on the shore, a moved landmark), and kept in
// SQLite so that a restart registers to the same keyframe.
#pragma once

#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "daemon/store.h"
#include "measure/registration.h"
#include "measure/segmentation_cues.h"

namespace icewatch::daemon {

struct ReferencePolicy {
  // A registration below this quality (the ECC correlation, 0..1), or a rejected one, is poor.
  double refresh_quality = 0.85;
  // After this many consecutive patrols with a poor registration (>= 1), the keyframe is rebuilt
  // from the current frame, if that frame's own shoreline fit (or marker anchor) is accepted.
  int refresh_patrols = 2;
  // A stored keyframe is used only while the station's reported pose stays within this (pan and
  // tilt, degrees; zoom, 0..1) of the keyframe's: a re-planned station is another view.
  double max_pose_change_deg = 0.5;
  double max_zoom_change = 0.01;
  void Check() const;  // throws std::invalid_argument naming the field
};

// Encodes a keyframe (grey frame and land mask as PNG) with its station, camera, frame time, the
// head's reported pose and the camera calibration (JSON text) it was built with.
ReferenceRecord ReferenceFromKeyframe(const measure::KeyframeStore::Keyframe& key,
                                      const std::string& station, const std::string& camera_id,
                                      Clock::time_point time, const drivers::PtzPosition& reported,
                                      const std::string& calibration);
// Decodes one; throws std::invalid_argument naming the station and camera if a blob is not an
// image, or the mask's size differs from the frame's.
measure::KeyframeStore::Keyframe KeyframeFromReference(const ReferenceRecord& r);

// Whether a stored keyframe may serve a frame of its station: same calibration and (within the
// policy) reported pose. `why` receives the reason when not. (The image size is checked once
// decoded.)
bool ReferenceMatches(const ReferenceRecord& r, const drivers::PtzPosition& reported,
                      const std::string& calibration,
                      const ReferencePolicy& policy, std::string* why);

// Where the references are: the Store, or memory when there is none (tests, dry runs).
// Store failures are logged, not thrown: a patrol goes on without its keyframe.
class ReferenceBook {
 public:
  explicit ReferenceBook(Store* store = nullptr) : store_(store) {}
  std::optional<ReferenceRecord> Find(const std::string& station, const std::string& camera_id);
  void Put(const ReferenceRecord& r);
  void UpdateQuality(const std::string& station, const std::string& camera_id, double quality,
                     int poor_patrols);
  // Metadata of every reference (blobs empty).
  std::vector<ReferenceRecord> List();
  // Forgets the memory's references (the Store's are deleted by Store::DeleteLearnt); returns
  // how many there were.
  int ClearMemory();
  bool persistent() const { return store_ != nullptr; }

 private:
  Store* store_;
  std::mutex mutex_;
  std::map<std::pair<std::string, std::string>, ReferenceRecord> memory_;
};

// ---- open-water appearance references (issue 18) ----
//
// A station's open-water reference per camera is recorded only from patrols run while the
// operator has declared the reservoir open water (Store::DeclareOpenWater; a segmentation never
// trains itself on its own guesses), folded frame by frame (measure::AddToReference), and given
// to the segmentation of the station's later frames at the same reported pose
// (measure::ProcessStation's AppearanceStore).

// SurfaceStats <-> the stats_json column: {"pixels", "l", "l_spread", "a", "b", "texture"}.
std::string AppearanceStatsToJson(const measure::SurfaceStats& s);
// Throws std::invalid_argument naming the station, camera and field when a field is missing or
// not a number, or pixels is not positive.
measure::SurfaceStats AppearanceStatsFromJson(const AppearanceRecord& r);
// The record as the measure/ reference: its stats and frame count.
measure::AppearanceReference AppearanceReferenceOf(const AppearanceRecord& r);

// Whether the head's reported pose is within the policy's pose and zoom change of `stored`;
// `why` receives the reason when not.
bool PoseMatches(const drivers::PtzPosition& stored, const drivers::PtzPosition& reported,
                 const ReferencePolicy& policy, std::string* why);

// The appearance references and declarations in the Store. Without a store (tests, dry runs)
// there is none: no operator can declare open water, so nothing is recorded or used. Reads that
// fail are logged and give nothing (a patrol goes on without references); a failed write is
// logged and returns false.
class AppearanceBook {
 public:
  explicit AppearanceBook(Store* store = nullptr) : store_(store) {}
  std::vector<AppearanceRecord> List();
  std::optional<OpenWaterDeclaration> Active(Clock::time_point now);
  bool Record(std::int64_t declaration_id, Clock::time_point now,
              const std::vector<AppearanceRecord>& references);
  // The running patrol run (id, patrol name).
  std::optional<std::pair<std::int64_t, std::string>> RunningPatrol();

 private:
  Store* store_;
};

}  // namespace icewatch::daemon
