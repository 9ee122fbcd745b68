// camsim's ONVIF services (device ver10, media ver10, PTZ ver20), following the WSDLs in
// shared/onvif-wsdl. Each handler returns the content of the response Body (prefixes tds trt
// tptz tt as declared by SoapEnvelope) or throws SoapFault.
//
// Position spaces (GetNodes advertises both):
//   generic  PositionGenericSpace: pan x -1..1 <-> -180..180 deg (linear), tilt y -1..1 <->
//            the scenario's tilt range [tilt_min, tilt_max] deg (y = -1 is tilt_min; tilt is
//            positive looking down), zoom 0..1 as is. GetStatus and GetPresets report generic.
//   degrees  SphericalPositionSpaceDegrees: x = pan deg, y = tilt deg (same sign conventions).
//   Relative moves: TranslationGenericSpace (x 1.0 = 180 deg, y 1.0 = half the tilt range) or
//   SphericalTranslationSpaceDegrees. Continuous: VelocityGenericSpace (-1..1 of full speed;
//   the head runs to its limit until Stop). Speeds: GenericSpeedSpace 0..1.
#pragma once

#include <string>

#include "tools/camsim/camera_context.h"
#include "tools/camsim/soap_envelope.h"

namespace icewatch::camsim {

inline constexpr const char* kProfileToken = "profile_1";
inline constexpr const char* kVideoSourceToken = "vs_1";
inline constexpr const char* kPtzNodeToken = "ptz_node_1";
inline constexpr const char* kPtzConfigToken = "ptz_cfg_1";

// The ONVIF device, media and PTZ service paths, all on the camera's HTTP port.
inline constexpr const char* kDevicePath = "/onvif/device_service";
inline constexpr const char* kMediaPath = "/onvif/media_service";
inline constexpr const char* kPtzPath = "/onvif/ptz_service";
inline constexpr const char* kSnapshotPath = "/snapshot.jpg";

std::string HandleDeviceOp(const CameraContext& camera, const SoapRequest& request);
std::string HandleMediaOp(const CameraContext& camera, const SoapRequest& request);
std::string HandlePtzOp(const CameraContext& camera, const SoapRequest& request);

// Dispatches on the operation's namespace; unknown namespaces and operations get
// env:Receiver / ter:ActionNotSupported.
std::string HandleOnvifOp(const CameraContext& camera, const SoapRequest& request);
// The one operation served without credentials (ONVIF core: GetSystemDateAndTime).
bool IsUnauthenticatedOp(const SoapRequest& request);

// Position space mapping (degrees in the camera's reported frame <-> generic -1..1).
double GenericXFromPan(double pan_deg);
double PanFromGenericX(double x);
double GenericYFromTilt(double tilt_deg, const PtzLimits& limits);
double TiltFromGenericY(double y, const PtzLimits& limits);

// Shared XML fragments.
std::string PtzVectorXml(const PtzPose& pose, const PtzLimits& limits);
std::string PtzConfigurationXml(const CameraContext& camera, const char* element);
std::string FormatNumber(double v);
void CheckProfileToken(const SoapRequest& request);  // throws ter:NoProfile

}  // namespace icewatch::camsim
