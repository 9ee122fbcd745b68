// A first calibration with no prior on the pan-zero azimuth (a head is bolted at any heading) and
// a loose one on the tilt offset: plan a sweep of the whole pan circle at the zoom that shows the
// nearest ground-control markers, then solve the mount (pan zero, tilt offset; roll 0) from the
// markers the sweep found (sightings: reported pan/tilt/zoom, marker pixel, the GCP's surveyed
// ENU). The result aims the zoomed-in passes of the full calibration (measure/calibration.h).
// Conventions of DESIGN.md section 2; degrees at the boundary.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "measure/camera_model.h"
#include "measure/ptz_pose.h"

namespace icewatch::measure {

struct MountSweepOptions {
  // Side of the printed marker, black border included (m), the smallest on the site. Sets the
  // zoom: the sweep must resolve the markers it is meant to find.
  double marker_side_m = 0.45;
  // Marker side wanted in the sweep frames (px) at the farthest of the GCPs the sweep is for.
  // The detector drops markers under ~10 px (GcpDetectionOptions.min_side_px); the margin covers
  // a board seen obliquely and the lens's focal tolerance.
  double marker_px = 16.0;
  // Fraction of the field of view two neighbouring frames share (0..0.9): a marker cut by the
  // frame edge in one is whole in the next.
  double overlap = 0.25;
  // |tilt offset| expected below this (deg): the tilt rows cover every GCP's depression +- it.
  double tilt_prior_deg = 3.0;
  // The zoom is the widest that resolves the markers of this many GCPs, the nearest ones (a
  // board may face away from one camera: more than one is needed to agree on a mount).
  int sweep_gcps = 3;
  void Check() const;  // throws std::invalid_argument naming the field
};

// One frame of the sweep: a commanded head position.
struct SweepPose {
  double pan_deg = 0.0;  // in [-180, 180)
  double tilt_deg = 0.0;
  double zoom = 0.0;
};

struct MountSweepPlan {
  std::vector<SweepPose> poses;  // row by row, the pan direction alternating (short head moves)
  double zoom = 0.0;
  double hfov_deg = 0.0, vfov_deg = 0.0;  // nominal field of view at that zoom
  int rows = 0, frames_per_row = 0;
  std::vector<int> gcps_resolved;  // indices (into gcps_in_enu) the zoom is chosen for
};

// The sweep for a camera at center_in_enu with the lens's datasheet, whose head tilts within
// [tilt_min_deg, tilt_max_deg]. Throws std::invalid_argument if gcps_in_enu is empty or a GCP is
// at the camera.
MountSweepPlan PlanMountSweep(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                              const std::vector<Eigen::Vector3d>& gcps_in_enu, double tilt_min_deg,
                              double tilt_max_deg, const MountSweepOptions& options = {});

// One marker found in one sweep frame.
struct MountSighting {
  std::string gcp_id;
  Eigen::Vector3d gcp_in_enu = Eigen::Vector3d::Zero();
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();  // marker centre in the distorted image
  double pan_deg = 0.0;                             // reported by the head for that frame
  double tilt_deg = 0.0;
  double zoom = 0.0;
  int frame = -1;
};

// The pan zero and tilt offset (roll 0, nominal lens) under which the sighting's pixel looks
// exactly at its GCP; false if no depression does (the pixel's ray cannot reach that elevation).
bool MountFromSighting(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                       const MountSighting& sighting, MountOffsets* mount);

struct CoarseMountOptions {
  // Sightings whose single-sighting mounts agree within this (deg, pan zero and tilt offset each)
  // support one mount. Covers what roll 0 and the nominal lens leave out (a 3 % focal error is
  // 0.4 deg at 14 deg off the axis) and the head's pointing noise.
  double agree_deg = 1.0;
  // A single-sighting tilt offset beyond this (deg) is not this camera's mount (a false marker).
  double tilt_prior_deg = 3.0;
  // Distinct GCPs that must agree.
  int min_gcps = 2;
  void Check() const;
};

struct CoarseMount {
  bool ok = false;
  std::string problem;  // why not ok, for the user
  MountOffsets mount;   // roll 0
  std::vector<int> inliers;  // indices into the sightings that support the mount
  int gcps = 0;              // distinct GCPs among the inliers
  std::vector<std::string> gcp_ids;
  double rms_deg = 0.0;  // angular scatter of the inliers' single-sighting mounts about it
  double rms_px = 0.0;   // inliers' pixel residual under the mount (nominal lens, roll 0)
};

// The mount most sightings of distinct GCPs agree on (a consensus over the single-sighting
// mounts, then their mean). Never throws on data: ok = false with the reason.
CoarseMount SolveCoarseMount(const Eigen::Vector3d& center_in_enu, const LensDatasheet& lens,
                             const std::vector<MountSighting>& sightings,
                             const CoarseMountOptions& options = {});

}  // namespace icewatch::measure
