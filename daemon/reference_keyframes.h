// The reference keyframes icewatchd keeps per station and camera (issue 20), as the benchmark's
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

}  // namespace icewatch::daemon
