// Hikvision ISAPI subset (PTZCtrl status/absolute/presets, picture) over the camera head.
// Units as the vendor's ISAPI: AbsoluteHigh azimuth 0..3599 in tenths of a degree (clockwise),
// elevation in tenths of a degree (positive looking down, as the head's tilt), absoluteZoom in
// tenths of the zoom ratio (10 = 1x; ratio = focal(zoom) / focal(0) from the lens curve).
#pragma once

#include <string>

#include "tools/camsim/camera_context.h"

namespace icewatch::camsim {

struct HttpReply {
  int status = 200;
  std::string content_type = "application/xml";
  std::string body;
};

// True when path belongs to the ISAPI subset camsim serves (so the caller authenticates it).
bool IsIsapiPath(const std::string& path);
HttpReply HandleIsapi(const CameraContext& camera, const std::string& method,
                      const std::string& path, const std::string& body);

double ZoomRatio(const sim::Curve& zoom_curve_mm, double zoom);
double ZoomFromRatio(const sim::Curve& zoom_curve_mm, double ratio);

}  // namespace icewatch::camsim
