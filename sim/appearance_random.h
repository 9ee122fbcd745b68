// Random plausible appearances of a winter lake for the renderer (issue 18, "An honest
// simulator"), so that segmentation is judged on more than the first palette.
//
// The ranges come from issue 18's CIELAB statistics of real webcam frames inside the lake
// (L* 0..100, a*, b*): snow on ice L* 46-66, a* -1.7..+2.4, b* -0.5..+7.4 (overcast or sun);
// bare grey ice L* 31-53, a* -1.4..+2.7, b* +0.9..+2.4; open water L* 33-51, a* -12.6..+2.5,
// b* -16.7..+6.3 (overcast, fog or sun; L* sd 2.3-22 with reflections). Snow is drawn at a
// rendered L* of 44-68 under overcast and 56-84 in sunshine (the upper end keeps the first
// palette's bright snow in the distribution); grey ice at 31-53; thin clear ice dark (12-32).
// Water body colours are drawn per tint class inside the table's a*/b* span (blue-ish, grey,
// dark, greenish, yellowish-brown); the rendered water is lighter than its body colour where it
// reflects the sky at grazing angles.
#pragma once

#include <Eigen/Core>
#include <string>

#include "sim/scenario.h"

namespace icewatch::sim {

// A plausible random appearance for an epoch of this surface, deterministic in seed (the same
// seed and surface give the same fields on every platform).
// Land snow (Appearance::land_snow) follows the season the surface implies: snow on the lake
// means snow on the land nearly always; grey or clear ice sometimes under snow-covered land; an
// epoch without ice (ice_present false: open water in late autumn or after the melt) rarely.
// The land-snow draw comes last, so every other field is the same for both values of
// ice_present.
Appearance RandomAppearance(unsigned seed, IceSurface surface, bool ice_present = true);

// A short class name for reports: comma-separated parts "<ice>, <sky>, water <tint>[ mirror]"
// and ", fog" or ", haze" when the visibility is short, e.g. "snow dull, overcast, water dark
// mirror, haze" or "clear ice, sun, water blue". Ice: snow bright | snow dull | snow wet |
// grey ice | grey ice wet | clear ice; sky: sun | low sun | low sun glare | sun glare | overcast;
// tint: blue | grey | dark | green | brown.
std::string AppearanceClass(const Appearance& a, IceSurface surface);

// The renderer's diffuse light factor for an appearance: (0.78 + 0.22 s) x light, where s is the
// sine of the sun's elevation (clear sky, >= 0) or 0.35 (overcast). Surface colours are scaled by
// it before fog.
double DiffuseLight(const Appearance& a);

// CIELAB (D65, L* 0..100) <-> 8-bit sRGB [b, g, r] (clamped to 0..255).
Eigen::Vector3f BgrFromLab(double l, double a, double b);
Eigen::Vector3d LabFromBgr(const Eigen::Vector3f& bgr);

}  // namespace icewatch::sim
