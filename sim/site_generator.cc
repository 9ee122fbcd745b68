#include "sim/site_generator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>

namespace icewatch::sim {
namespace {

using nlohmann::json;
using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Uniform and normal draws from the raw mt19937_64 stream (std distributions differ between
// standard libraries; this does not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : g_(seed) {}
  double U() { return static_cast<double>(g_() >> 11) * 0x1.0p-53; }
  double U(double lo, double hi) { return lo + (hi - lo) * U(); }
  int Int(int lo, int hi) {  // inclusive
    return lo + static_cast<int>(U() * (hi - lo + 1) * (1.0 - 1e-12));
  }
  bool Chance(double p) { return U() < p; }
  double Normal() {
    const double u1 = std::max(U(), 1e-300), u2 = U();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
  std::uint32_t Bits() { return static_cast<std::uint32_t>(g_() >> 32); }

 private:
  std::mt19937_64 g_;
};

double Round(double x, double step) { return std::round(x / step) * step; }
Vec2 Round(const Vec2& p) { return {Round(p.x(), 1e-3), Round(p.y(), 1e-3)}; }
double Cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

bool Inside(const Ring& ring, const Vec2& p) {  // even-odd
  bool in = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) &&
        p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      in = !in;
    }
  }
  return in;
}

bool InsidePolygons(const std::vector<Polygon>& polygons, const Vec2& p) {
  for (const Polygon& pg : polygons) {
    bool in = false;
    for (const Ring& r : pg) in = in != Inside(r, p);
    if (in) return true;
  }
  return false;
}

double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b) {
  const Vec2 ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

double RingDistance(const Ring& ring, const Vec2& p) {
  double d = 1e300;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    d = std::min(d, SegmentDistance(p, ring[i], ring[(i + 1) % ring.size()]));
  }
  return d;
}

// Parameters t in (0, 1) where segment p->q crosses ring's edges.
void Crossings(const Vec2& p, const Vec2& q, const Ring& ring, std::vector<double>* ts) {
  const Vec2 r = q - p;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2 s = ring[(i + 1) % ring.size()] - a;
    const double den = Cross(r, s);
    if (std::abs(den) < 1e-15) continue;  // parallel: no proper crossing
    const double t = Cross(a - p, s) / den;
    const double u = Cross(a - p, r) / den;
    if (t > 0.0 && t < 1.0 && u >= 0.0 && u <= 1.0) ts->push_back(t);
  }
}

// Sum of cross(a, b) over the pieces of edge p->q that lie inside (by inside_fn), the pieces
// split where the edge crosses any of the other region's rings.
template <typename InsideFn>
double InsidePieces(const Vec2& p, const Vec2& q, const std::vector<const Ring*>& other,
                    InsideFn&& inside_fn) {
  std::vector<double> ts{0.0, 1.0};
  for (const Ring* r : other) Crossings(p, q, *r, &ts);
  std::sort(ts.begin(), ts.end());
  double sum = 0.0;
  for (std::size_t k = 0; k + 1 < ts.size(); ++k) {
    if (ts[k + 1] - ts[k] < 1e-12) continue;
    const Vec2 a = p + ts[k] * (q - p), b = p + ts[k + 1] * (q - p);
    if (inside_fn(0.5 * (a + b))) sum += Cross(a, b);
  }
  return sum;
}

// ---- shoreline ----

struct Shoreline {
  Ring ring;                   // CCW, mm-rounded
  Vec2 kernel = Vec2::Zero();  // every ray from here meets the ring once (star-shaped)
  bool convex = false;
  double across_m = 0.0;
};

double Across(const Ring& ring) {
  double d = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    for (std::size_t j = i + 1; j < ring.size(); ++j) d = std::max(d, (ring[i] - ring[j]).norm());
  }
  return d;
}

bool IsConvex(const Ring& ring) {
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& a = ring[i];
    const Vec2& b = ring[(i + 1) % ring.size()];
    const Vec2& c = ring[(i + 2) % ring.size()];
    if (Cross(b - a, c - b) < 0.0) return false;
  }
  return true;
}

// r(theta) of a star-shaped outline: low harmonics, plus bays (outward lobes) and headlands for
// a non-convex one; then stretched, rotated and scaled to the drawn extent.
Shoreline MakeShoreline(Rng& rng, double across) {
  const bool convex = rng.Chance(0.3);
  constexpr int kVertices = 128;
  std::vector<double> amp, phase;
  struct Lobe {
    double at, width, depth;
  };
  std::vector<Lobe> lobes;
  if (convex) {
    amp = {0.0, 0.0, rng.U(0.0, 0.12), rng.U(0.0, 0.03)};  // 5 a2 + 10 a3 < 1: convex
  } else {
    amp = {0.0, 0.0, rng.U(0.0, 0.12), rng.U(0.0, 0.08), rng.U(0.0, 0.06), rng.U(0.0, 0.04)};
    for (int i = 0, n = rng.Int(1, 4); i < n; ++i) {  // bays
      lobes.push_back({rng.U(0.0, 2 * kPi), rng.U(0.1, 0.22), rng.U(0.15, 0.5)});
    }
    for (int i = 0, n = rng.Int(0, 2); i < n; ++i) {  // headlands
      lobes.push_back({rng.U(0.0, 2 * kPi), rng.U(0.1, 0.25), -rng.U(0.1, 0.25)});
    }
  }
  for (std::size_t k = 0; k < amp.size(); ++k) phase.push_back(rng.U(0.0, 2 * kPi));
  const double aspect = rng.U(1.0, convex ? 1.6 : 2.2);
  const double rotation = rng.U(0.0, kPi);
  Ring raw;
  for (int i = 0; i < kVertices; ++i) {
    const double th = 2 * kPi * i / kVertices;
    double r = 1.0;
    for (std::size_t k = 2; k < amp.size(); ++k) r += amp[k] * std::cos(k * th + phase[k]);
    for (const Lobe& l : lobes) {
      const double d = std::remainder(th - l.at, 2 * kPi);
      r += l.depth * std::exp(-0.5 * d * d / (l.width * l.width));
    }
    r = std::max(r, 0.35);
    const Vec2 p(aspect * r * std::cos(th), r * std::sin(th));
    raw.emplace_back(std::cos(rotation) * p.x() - std::sin(rotation) * p.y(),
                     std::sin(rotation) * p.x() + std::cos(rotation) * p.y());
  }
  const double scale = across / Across(raw);
  Shoreline s;
  Vec2 centroid = Vec2::Zero();
  for (const Vec2& p : raw) centroid += scale * p;
  centroid /= raw.size();
  for (const Vec2& p : raw) s.ring.push_back(Round(scale * p - centroid));
  s.kernel = -centroid;  // the polar origin, moved with the ring
  s.convex = IsConvex(s.ring);
  s.across_m = Across(s.ring);
  return s;
}

Vec2 OutwardNormal(const Ring& ring, std::size_t i) {
  const std::size_t n = ring.size();
  const Vec2 t = ring[(i + 1) % n] - ring[(i + n - 1) % n];
  return Vec2(t.y(), -t.x()).normalized();
}

// A point `setback` m inland of vertex i, or nothing when the land there is too narrow (the
// normal runs into the water of a bay).
std::optional<Vec2> Inland(const Ring& ring, std::size_t i, double setback) {
  const Vec2 p = ring[i] + setback * OutwardNormal(ring, i);
  if (Inside(ring, p) || RingDistance(ring, p) < 0.8 * setback) return std::nullopt;
  return p;
}

// Values along the ring's vertices in [lo, hi], smooth (a few harmonics).
std::vector<double> SmoothAlong(Rng& rng, std::size_t n, double lo, double hi) {
  const int harmonics = 3;
  std::vector<double> a, ph;
  for (int k = 1; k <= harmonics; ++k) {
    a.push_back(rng.U(0.0, 1.0) / k);
    ph.push_back(rng.U(0.0, 2 * kPi));
  }
  std::vector<double> v(n);
  double vmin = 1e300, vmax = -1e300;
  for (std::size_t i = 0; i < n; ++i) {
    double x = 0.0;
    for (int k = 1; k <= harmonics; ++k) x += a[k - 1] * std::cos(2 * kPi * k * i / n + ph[k - 1]);
    v[i] = x;
    vmin = std::min(vmin, x);
    vmax = std::max(vmax, x);
  }
  for (double& x : v) x = lo + (hi - lo) * (vmax > vmin ? (x - vmin) / (vmax - vmin) : 0.5);
  return v;
}

// ---- cameras ----

struct CameraPlace {
  Vec3 enu;
  std::size_t vertex = 0;
};

struct Layout {
  CameraPlace cam[2];
  bool opposite = false;
};

double AngleAt(const Vec2& kernel, const Vec2& a, const Vec2& b) {
  return std::abs(std::remainder(std::atan2((a - kernel).y(), (a - kernel).x()) -
                                     std::atan2((b - kernel).y(), (b - kernel).x()),
                                 2 * kPi));
}

// Two cameras on land by the shore: on one shore (seen from the kernel less than 90 deg apart)
// or on opposite shores (more than 120 deg apart), baseline 60-250 m, 6-20 m above the surface.
std::optional<Layout> PlaceCameras(Rng& rng, const Shoreline& s, double surface_up) {
  const std::size_t n = s.ring.size();
  const bool want_opposite = rng.Chance(0.5);
  for (int mode = 0; mode < 2; ++mode) {
    const bool opposite = want_opposite && mode == 0;
    if (!want_opposite && mode == 1) break;
    for (int attempt = 0; attempt < 30; ++attempt) {
      const std::size_t i = static_cast<std::size_t>(rng.Int(0, static_cast<int>(n) - 1));
      const auto c1 = Inland(s.ring, i, rng.U(2.0, 12.0));
      if (!c1) continue;
      const double target = rng.U(60.0, 250.0);
      const double setback2 = rng.U(2.0, 12.0);
      std::optional<Vec2> best;
      std::size_t best_j = 0;
      for (std::size_t j = 0; j < n; ++j) {
        const double sep = AngleAt(s.kernel, s.ring[i], s.ring[j]);
        if (opposite ? sep < 120 * kDeg : sep > 90 * kDeg) continue;
        const auto c2 = Inland(s.ring, j, setback2);
        if (!c2) continue;
        const double b = (*c2 - *c1).norm();
        if (b < 60.0 || b > 250.0) continue;
        if (!best || std::abs(b - target) < std::abs((*best - *c1).norm() - target)) {
          best = c2;
          best_j = j;
        }
      }
      if (!best) continue;
      Layout l;
      l.opposite = opposite;
      l.cam[0] = {Vec3(Round(c1->x(), 1e-3), Round(c1->y(), 1e-3),
                       Round(surface_up + rng.U(6.0, 20.0), 1e-3)),
                  i};
      l.cam[1] = {Vec3(Round(best->x(), 1e-3), Round(best->y(), 1e-3),
                       Round(surface_up + rng.U(6.0, 20.0), 1e-3)),
                  best_j};
      return l;
    }
  }
  return std::nullopt;
}

// The catalogue: reservoir-a's camera model (1/2.8" 1080p, 4.8-120 mm); the PTZ error fields
// are drawn per camera.
json CameraJson(Rng& rng, const std::string& id, const Vec3& enu, unsigned seed, bool imperfect) {
  json truth = {
      {"pan_zero_azimuth_deg", Round(rng.U(0.0, 360.0), 1e-4)},
      {"tilt_offset_deg", Round(rng.U(-1.5, 1.5), 1e-4)},
      {"roll_deg", Round(rng.U(-0.4, 0.4), 1e-4)},
      {"focal_scale", Round(1.0 + rng.U(-0.03, 0.03), 1e-5)},
      {"principal_offset_px", {Round(rng.U(-4.0, 4.0), 0.01), Round(rng.U(-4.0, 4.0), 0.01)}}};
  const double k1_offset = Round(rng.U(-0.02, 0.02), 1e-5);
  if (imperfect) truth["k1_offset"] = k1_offset;
  return {{"id", id},
          {"enu", {enu.x(), enu.y(), enu.z()}},
          {"truth", truth},
          {"sensor", {{"width", 1920}, {"height", 1080}, {"pixel_um", 2.9}}},
          {"lens",
           {{"zoom_curve_mm",
             {{0.0, 4.8}, {0.1, 9.6}, {0.25, 21.0}, {0.5, 45.0}, {0.75, 78.0}, {1.0, 120.0}}},
            {"k1", {{0.0, -0.28}, {0.25, -0.05}, {1.0, 0.0}}},
            {"k2", {{0.0, 0.07}, {1.0, 0.0}}}}},
          {"ptz",
           {{"pan_speed_dps", 120.0},
            {"tilt_speed_dps", 60.0},
            {"zoom_full_range_s", 4.0},
            {"settle_s", 0.6},
            {"repeatability_deg", Round(rng.U(0.02, 0.1), 1e-4)},
            {"backlash_deg", Round(rng.U(0.02, 0.05), 1e-4)},
            {"report_resolution_deg", 0.01},
            {"tilt_range_deg", {-5.0, 90.0}}}},
          {"wind",
           {{"jitter_deg", Round(rng.U(0.005, 0.02), 1e-4)},
            {"period_s", Round(rng.U(1.2, 3.0), 0.01)}}},
          {"seed", seed}};
}

// ---- GCPs and landmarks ----

struct Box {  // a landmark footprint (square) and height
  Vec2 centre;
  double half_width, top_up;
};

// Whether box (grown by margin) hides target from eye: the sight line crosses the box's
// footprint lower than its top (+0.3 m).
bool Hides(const Box& box, const Vec3& eye, const Vec3& target, double margin) {
  const Vec2 a = eye.head<2>(), d = target.head<2>() - a;
  const double h = box.half_width + margin;
  double t0 = 0.0, t1 = 1.0;
  for (int k = 0; k < 2; ++k) {
    const double lo = box.centre[k] - h - a[k], hi = box.centre[k] + h - a[k];
    if (std::abs(d[k]) < 1e-12) {
      if (lo > 0.0 || hi < 0.0) return false;
      continue;
    }
    double ta = lo / d[k], tb = hi / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    if (t0 > t1) return false;
  }
  const double dz = target.z() - eye.z();
  return std::min(eye.z() + t0 * dz, eye.z() + t1 * dz) < box.top_up + 0.3;
}

struct GcpPlace {
  Vec3 truth;
  Vec3 normal;  // the board faces the cameras' mean position
};

// Candidate GCP boards 1.5-4 m inland, 1.1-1.5 m above the surface, facing the cameras, seen
// from the front (the line of sight < 60 deg off the board's normal, in 3D) by both from
// 20-600 m.
std::vector<GcpPlace> GcpCandidates(Rng& rng, const Shoreline& s, const Layout& l,
                                    double surface_up) {
  const Vec3 mean = 0.5 * (l.cam[0].enu + l.cam[1].enu);
  std::vector<GcpPlace> out;
  for (std::size_t i = 0; i < s.ring.size(); i += 2) {
    const auto p = Inland(s.ring, i, rng.U(1.5, 4.0));
    const double up = surface_up + rng.U(1.1, 1.5);
    if (!p) continue;
    GcpPlace g;
    g.truth = Vec3(Round(p->x(), 1e-3), Round(p->y(), 1e-3), Round(up, 1e-3));
    Vec3 nrm = mean - g.truth;
    nrm.z() = 0.0;
    g.normal = nrm.normalized();
    bool ok = true;
    for (const CameraPlace& c : l.cam) {
      const Vec3 to = c.enu - g.truth;
      const double d = to.head<2>().norm();
      ok = ok && d > 20.0 && d < 600.0 && to.normalized().dot(g.normal) > std::cos(60 * kDeg);
    }
    if (ok) out.push_back(g);
  }
  return out;
}

double Azimuth(const Vec3& from, const Vec3& to) {
  return std::atan2(to.x() - from.x(), to.y() - from.y());
}

// 4-8 of the candidates, spread in azimuth: each next one maximises the smallest separation
// (over both cameras) from those already chosen.
std::vector<GcpPlace> ChooseGcps(Rng& rng, const std::vector<GcpPlace>& cand, const Layout& l) {
  const int want = rng.Int(4, 8);
  std::vector<GcpPlace> chosen;
  if (static_cast<int>(cand.size()) < want) return chosen;
  std::vector<bool> used(cand.size(), false);
  const std::size_t first = static_cast<std::size_t>(rng.Int(0, static_cast<int>(cand.size()) - 1));
  chosen.push_back(cand[first]);
  used[first] = true;
  while (static_cast<int>(chosen.size()) < want) {
    double best = -1.0;
    std::size_t best_k = 0;
    for (std::size_t k = 0; k < cand.size(); ++k) {
      if (used[k]) continue;
      double sep = 1e300;
      for (const GcpPlace& g : chosen) {
        if ((g.truth - cand[k].truth).head<2>().norm() < 12.0) sep = -1.0;
        for (const CameraPlace& c : l.cam) {
          sep =
              std::min(sep, std::abs(std::remainder(
                                Azimuth(c.enu, g.truth) - Azimuth(c.enu, cand[k].truth), 2 * kPi)));
        }
      }
      if (sep > best) {
        best = sep;
        best_k = k;
      }
    }
    if (best < 1.0 * kDeg) break;
    chosen.push_back(cand[best_k]);
    used[best_k] = true;
  }
  if (static_cast<int>(chosen.size()) < 4) chosen.clear();
  return chosen;
}

struct LandmarkPlace {
  std::string kind;
  Box box;
};

// Trees, buildings and posts on the land: never hiding a GCP or a shoreline vertex from a
// camera, nor standing on another object or within 25 m of a camera.
std::vector<LandmarkPlace> PlaceLandmarks(Rng& rng, const Shoreline& s, const Layout& l,
                                          const std::vector<GcpPlace>& gcps, double surface_up) {
  std::vector<LandmarkPlace> out;
  const int want = rng.Int(6, 14);
  for (int attempt = 0; attempt < 400 && static_cast<int>(out.size()) < want; ++attempt) {
    LandmarkPlace lm;
    const double kind = rng.U();
    double height, width, setback;
    if (kind < 0.5) {
      lm.kind = "tree";
      height = rng.U(5.0, 14.0);
      width = rng.U(2.0, 6.0);
      setback = rng.U(3.0, 30.0);
    } else if (kind < 0.75) {
      lm.kind = "building";
      height = rng.U(3.0, 9.0);
      width = rng.U(5.0, 14.0);
      setback = rng.U(8.0, 40.0);
    } else {
      lm.kind = "post";
      height = rng.U(2.0, 5.0);
      width = rng.U(0.25, 0.6);
      setback = rng.U(1.0, 6.0);
    }
    const std::size_t i = static_cast<std::size_t>(rng.Int(0, static_cast<int>(s.ring.size()) - 1));
    const auto p = Inland(s.ring, i, setback);
    if (!p) continue;
    lm.box = {Round(*p), Round(0.5 * width, 1e-3), surface_up + Round(height, 0.01)};
    bool ok = RingDistance(s.ring, lm.box.centre) > lm.box.half_width * std::sqrt(2.0) + 1.0;
    for (const CameraPlace& c : l.cam) {
      ok = ok && (c.enu.head<2>() - lm.box.centre).norm() > 25.0 + lm.box.half_width;
      for (const GcpPlace& g : gcps) ok = ok && !Hides(lm.box, c.enu, g.truth, 1.0);
      for (const Vec2& v : s.ring)
        ok = ok && !Hides(lm.box, c.enu, Vec3(v.x(), v.y(), surface_up), 0.5);
    }
    for (const GcpPlace& g : gcps) {
      ok = ok && (g.truth.head<2>() - lm.box.centre).norm() > lm.box.half_width * 1.5 + 2.0;
    }
    for (const LandmarkPlace& o : out) {
      ok = ok && (o.box.centre - lm.box.centre).norm() >
                     1.5 * (o.box.half_width + lm.box.half_width) + 1.0;
    }
    if (ok) out.push_back(lm);
  }
  return out;
}

// ---- ice ----

Ring Reversed(Ring r) {
  std::reverse(r.begin(), r.end());
  return r;
}

// The shoreline scaled about the kernel by s[i] per vertex (star-shaped: stays simple).
Ring ScaledRing(const Shoreline& s, const std::vector<double>& scale) {
  Ring out;
  for (std::size_t i = 0; i < s.ring.size(); ++i) {
    out.push_back(Round(s.kernel + scale[i] * (s.ring[i] - s.kernel)));
  }
  return out;
}

// Per-vertex scales that move the ring by `offset_m[i]` metres along each kernel ray (positive
// outward), never below min_scale.
std::vector<double> RadialScales(const Shoreline& s, const std::vector<double>& offset_m,
                                 double min_scale) {
  std::vector<double> out;
  for (std::size_t i = 0; i < s.ring.size(); ++i) {
    const double r = (s.ring[i] - s.kernel).norm();
    out.push_back(std::max(min_scale, 1.0 + offset_m[i] / r));
  }
  return out;
}

// A blob: star-shaped about c, radius r with 15 % noise, CCW.
Ring Blob(Rng& rng, const Vec2& c, double r, int vertices) {
  Ring out;
  const double ph = rng.U(0.0, 2 * kPi);
  const double a2 = rng.U(0.0, 0.25), a3 = rng.U(0.0, 0.1);
  for (int k = 0; k < vertices; ++k) {
    const double th = 2 * kPi * k / vertices;
    const double rr = r * (1.0 + a2 * std::cos(2 * th + ph) + a3 * std::cos(3 * th + 2 * ph) +
                           rng.U(-0.05, 0.05));
    out.push_back(Round(c + rr * Vec2(std::cos(th), std::sin(th))));
  }
  return out;
}

// A lead: a long narrow opening, a lens of length len and width w along direction dir, CW.
Ring Lead(Rng& rng, const Vec2& c, double len, double w, double dir) {
  const Vec2 u(std::cos(dir), std::sin(dir)), v(-u.y(), u.x());
  Ring out;
  constexpr int kHalf = 10;
  const double bend = rng.U(-0.15, 0.15) * len;
  for (int side = 0; side < 2; ++side) {
    for (int k = 0; k <= kHalf; ++k) {
      const double t = side == 0 ? -1.0 + 2.0 * k / kHalf : 1.0 - 2.0 * k / kHalf;
      if (side == 1 && (k == 0 || k == kHalf)) continue;
      const double half_w = 0.5 * w * std::sqrt(std::max(0.0, 1.0 - t * t)) * rng.U(0.8, 1.2);
      const double curve = bend * (1.0 - t * t);
      out.push_back(Round(c + 0.5 * len * t * u + (curve + (side == 0 ? -half_w : half_w)) * v));
    }
  }
  if (SignedArea(out) > 0.0) std::reverse(out.begin(), out.end());
  return out;
}

bool SegmentsCross(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  const double d1 = Cross(q - p, a - p), d2 = Cross(q - p, b - p);
  const double d3 = Cross(b - a, p - a), d4 = Cross(b - a, q - a);
  return ((d1 > 0) != (d2 > 0)) && ((d3 > 0) != (d4 > 0));
}

bool RingsCross(const Ring& r, const Ring& s) {
  for (std::size_t i = 0; i < r.size(); ++i) {
    for (std::size_t j = 0; j < s.size(); ++j) {
      if (SegmentsCross(r[i], r[(i + 1) % r.size()], s[j], s[(j + 1) % s.size()])) return true;
    }
  }
  return false;
}

bool RingInside(const Ring& inner, const Ring& outer, double margin) {
  for (const Vec2& p : inner) {
    if (!Inside(outer, p) || RingDistance(outer, p) < margin) return false;
  }
  return true;
}

Vec2 RandomPointIn(Rng& rng, const Ring& ring) {
  Vec2 lo = ring.front(), hi = ring.front();
  for (const Vec2& p : ring) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  for (int i = 0; i < 1000; ++i) {
    const Vec2 p(rng.U(lo.x(), hi.x()), rng.U(lo.y(), hi.y()));
    if (Inside(ring, p)) return p;
  }
  return 0.5 * (lo + hi);
}

// A 64-gon around the kernel enclosing the shoreline with 10 m to spare, CCW: the exterior of
// ice that reaches the shore everywhere (the clip to the waterline makes the edge).
Ring Enclosing(const Shoreline& s) {
  double r = 0.0;
  for (const Vec2& p : s.ring) r = std::max(r, (p - s.kernel).norm());
  r = r / std::cos(kPi / 64) + 10.0;
  Ring out;
  for (int k = 0; k < 64; ++k) {
    out.push_back(
        Round(s.kernel + r * Vec2(std::cos(2 * kPi * k / 64), std::sin(2 * kPi * k / 64))));
  }
  return out;
}

std::vector<Polygon> ShoreIce(Rng& rng, const Shoreline& s) {
  const std::size_t n = s.ring.size();
  const std::vector<double> width = SmoothAlong(rng, n, rng.U(3.0, 8.0), rng.U(15.0, 40.0));
  std::vector<double> in_m;
  for (double w : width) in_m.push_back(-w);
  return {{Enclosing(s), Reversed(ScaledRing(s, RadialScales(s, in_m, 0.3)))}};
}

std::vector<Polygon> SheetWithLeads(Rng& rng, const Shoreline& s) {
  const std::size_t n = s.ring.size();
  const std::vector<double> scale = SmoothAlong(rng, n, rng.U(0.5, 0.7), rng.U(1.02, 1.15));
  Polygon sheet{ScaledRing(s, scale)};
  for (int i = 0, want = rng.Int(1, 3), tries = 0; i < want && tries < 200; ++tries) {
    const Vec2 c = RandomPointIn(rng, sheet.front());
    const double len = rng.U(20.0, std::max(25.0, 0.4 * s.across_m));
    const Ring lead = Lead(rng, c, len, rng.U(2.0, 8.0), rng.U(0.0, kPi));
    if (!RingInside(lead, sheet.front(), 3.0) || !RingInside(lead, s.ring, 3.0)) continue;
    bool apart = true;
    for (std::size_t h = 1; h < sheet.size(); ++h) {
      apart = apart && !RingsCross(lead, sheet[h]) && !Inside(lead, sheet[h].front()) &&
              !Inside(sheet[h], lead.front());
      for (const Vec2& p : lead) apart = apart && RingDistance(sheet[h], p) > 3.0;
    }
    if (!apart) continue;
    sheet.push_back(lead);
    ++i;
  }
  return {sheet};
}

std::vector<Polygon> FullCover(Rng& rng, const Shoreline& s) {
  Polygon cover{Enclosing(s)};
  if (rng.Chance(0.5)) {  // an air hole / inflow polynya
    for (int tries = 0; tries < 100; ++tries) {
      const Ring hole = Reversed(Blob(rng, RandomPointIn(rng, s.ring), rng.U(4.0, 14.0), 16));
      if (RingInside(hole, s.ring, 4.0)) {
        cover.push_back(hole);
        break;
      }
    }
  }
  return {cover};
}

std::vector<Polygon> Floes(Rng& rng, const Shoreline& s) {
  std::vector<Polygon> out;
  std::vector<std::pair<Vec2, double>> placed;
  const int want = rng.Int(4, 12);
  const double r_max = std::clamp(0.08 * s.across_m, 8.0, 40.0);
  for (int tries = 0; tries < 400 && static_cast<int>(out.size()) < want; ++tries) {
    const Vec2 c = RandomPointIn(rng, s.ring);
    const double r = rng.U(4.0, r_max);
    // Most floes float free; some are pressed against the shore (clipped there).
    const double clearance = rng.Chance(0.25) ? 0.4 * r : 1.35 * r + 1.0;
    if (RingDistance(s.ring, c) < clearance) continue;
    bool apart = true;
    for (const auto& [pc, pr] : placed) apart = apart && (pc - c).norm() > 1.45 * (pr + r) + 3.0;
    if (!apart) continue;
    placed.emplace_back(c, r);
    out.push_back({Blob(rng, c, r, rng.Int(14, 22))});
  }
  return out;
}

std::string PickSurface(Rng& rng, double p_clear, double p_grey) {
  const double u = rng.U();
  return u < p_clear ? "clear" : u < p_clear + p_grey ? "grey" : "snow";
}

// The appearance of one epoch, drawn within docs/scenario-format.md's ranges (issue 18 schema);
// small on purpose: sim/appearance_random.h's RandomAppearance replaces it when it lands.
json DrawAppearance(Rng& rng, const std::string& surface, bool open_water) {
  const bool overcast = rng.Chance(0.45);
  static const int kWater[][3] = {
      {78, 66, 48}, {92, 90, 86}, {42, 40, 34}, {70, 92, 62}, {52, 76, 96}};
  const int* w = kWater[rng.Int(0, 4)];
  json water = json::array();
  for (int c = 0; c < 3; ++c) water.push_back(std::clamp(w[c] + rng.Int(-8, 8), 0, 255));
  const bool calm = rng.Chance(0.4);
  json a = {{"sky", overcast ? "overcast" : "clear"},
            {"light", Round(overcast ? rng.U(0.5, 0.85) : rng.U(0.8, 1.3), 0.01)},
            {"sun_azimuth_deg", Round(rng.U(130.0, 230.0), 0.1)},
            {"sun_elevation_deg", Round(rng.U(4.0, 30.0), 0.1)},
            {"fog_visibility_m",
             Round(rng.Chance(0.15) ? rng.U(600.0, 1500.0) : rng.U(3000.0, 20000.0), 1.0)},
            {"noise_sigma", Round(rng.U(1.0, 3.0), 0.01)},
            {"jpeg_quality", rng.Int(75, 92)},
            {"glare", !overcast && rng.Chance(0.3)},
            {"water_bgr", water},
            {"reflection", Round(calm ? rng.U(0.5, 0.9) : rng.U(0.0, 0.3), 0.01)},
            {"ripple", Round(calm ? rng.U(0.0, 0.4) : rng.U(0.6, 1.8), 0.01)}};
  const bool wet = !open_water && surface != "snow" && rng.Chance(0.3);
  a["wet"] = wet ? Round(rng.U(0.2, 0.7), 0.01) : 0.0;
  return a;
}

json RingJson(const Ring& r) {
  json out = json::array();
  for (const Vec2& p : r) out.push_back({p.x(), p.y()});
  return out;
}

json PolygonsJson(const std::vector<Polygon>& polys) {
  json out = json::array();
  for (const Polygon& pg : polys) {
    json rings = json::array();
    for (const Ring& r : pg) rings.push_back(RingJson(r));
    out.push_back(rings);
  }
  return out;
}

// The true waterline: the survey moved along its normals by 0.2-0.5 m, outward on some
// stretches of the shore and inward on others (a survey digitised in pieces).
Ring Waterline(Rng& rng, const Ring& survey) {
  const std::size_t n = survey.size();
  const std::vector<double> mag = SmoothAlong(rng, n, 0.2, 0.5);
  std::vector<std::size_t> breaks;
  for (int i = 0, k = rng.Int(3, 7); i < k; ++i) {
    breaks.push_back(static_cast<std::size_t>(rng.Int(0, static_cast<int>(n) - 1)));
  }
  std::sort(breaks.begin(), breaks.end());
  double sign = rng.Chance(0.5) ? 1.0 : -1.0;
  Ring out;
  for (std::size_t i = 0; i < n; ++i) {
    if (std::binary_search(breaks.begin(), breaks.end(), i)) sign = -sign;
    out.push_back(Round(survey[i] + sign * mag[i] * OutwardNormal(survey, i)));
  }
  return out;
}

struct Epoch {
  std::string kind, surface;
  std::vector<Polygon> polygons;
};

std::vector<Epoch> Winter(Rng& rng, const Shoreline& s) {
  std::vector<Epoch> e;
  e.push_back({"open water", "clear", {}});
  e.push_back({"shore ice", PickSurface(rng, 0.6, 0.4), ShoreIce(rng, s)});
  e.push_back({"sheet with leads", PickSurface(rng, 0.25, 0.5), SheetWithLeads(rng, s)});
  const std::string full = PickSurface(rng, 0.15, 0.25);
  e.push_back({"full cover", full, FullCover(rng, s)});
  if (rng.Chance(0.5)) {
    std::string other = full;
    while (other == full) other = PickSurface(rng, 0.3, 0.4);
    e.push_back({"full cover", other, FullCover(rng, s)});
  }
  e.push_back({"floes", PickSurface(rng, 0.2, 0.6), Floes(rng, s)});
  if (rng.Chance(0.5)) e.push_back({"open water", "clear", {}});
  return e;
}

}  // namespace

void SiteGeneratorOptions::Check() const {
  if (!(min_across_m >= 50.0) || !(max_across_m <= 2000.0) || !(min_across_m <= max_across_m)) {
    throw std::invalid_argument(
        "SiteGeneratorOptions: min_across_m/max_across_m must satisfy 50 <= min <= max <= 2000, "
        "got " +
        std::to_string(min_across_m) + "/" + std::to_string(max_across_m));
  }
}

double SignedArea(const Ring& ring) {
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) a += Cross(ring[i], ring[(i + 1) % ring.size()]);
  return 0.5 * a;
}

double ClippedArea(const std::vector<Polygon>& polygons, const Ring& clip) {
  std::vector<const Ring*> poly_rings;
  for (const Polygon& pg : polygons) {
    for (const Ring& r : pg) poly_rings.push_back(&r);
  }
  if (poly_rings.empty() || clip.size() < 3) return 0.0;
  const std::vector<const Ring*> clip_rings{&clip};
  double twice = 0.0;
  for (const Ring* r : poly_rings) {
    for (std::size_t i = 0; i < r->size(); ++i) {
      twice += InsidePieces((*r)[i], (*r)[(i + 1) % r->size()], clip_rings,
                            [&](const Vec2& p) { return Inside(clip, p); });
    }
  }
  for (std::size_t i = 0; i < clip.size(); ++i) {
    twice += InsidePieces(clip[i], clip[(i + 1) % clip.size()], poly_rings,
                          [&](const Vec2& p) { return InsidePolygons(polygons, p); });
  }
  return 0.5 * twice;
}

json GenerateSite(unsigned seed, const SiteGeneratorOptions& options) {
  options.Check();
  Rng rng(0x1ce5eedULL * 0x9E3779B97F4A7C15ULL ^ seed);
  const double surface_up = Round(rng.U(-3.0, 3.0), 0.01);
  // Draw the outline, then the cameras and GCPs on it; an outline that leaves no room for them
  // is drawn again (the stream continues: still deterministic).
  for (int attempt = 0;; ++attempt) {
    if (attempt == 200) throw std::runtime_error("GenerateSite: no valid site after 200 draws");
    const Shoreline shore = MakeShoreline(rng, rng.U(options.min_across_m, options.max_across_m));
    const std::optional<Layout> layout = PlaceCameras(rng, shore, surface_up);
    if (!layout) continue;
    const std::vector<GcpPlace> gcps =
        ChooseGcps(rng, GcpCandidates(rng, shore, *layout, surface_up), *layout);
    if (gcps.empty()) continue;
    const std::vector<LandmarkPlace> landmarks =
        PlaceLandmarks(rng, shore, *layout, gcps, surface_up);
    const bool imperfect = options.survey_imperfections;
    const Ring waterline = imperfect ? Waterline(rng, shore.ring) : shore.ring;

    json site;
    site["format"] = "icewatch-scenario/1";
    site["name"] = "generated-" + std::to_string(seed);
    site["origin"] = {{"lat", Round(rng.U(40.0, 62.0), 1e-6)},
                      {"lon", Round(rng.U(-120.0, 140.0), 1e-6)},
                      {"h", Round(rng.U(100.0, 2000.0), 0.1)}};
    site["surface_up_m"] = surface_up;
    site["reservoir"] = RingJson(shore.ring);
    site["reservoir_area_m2"] = Round(SignedArea(shore.ring), 0.1);
    if (imperfect) site["truth"] = {{"waterline", RingJson(waterline)}};
    site["cameras"] = json::array();
    const std::uint32_t cam_seed = rng.Bits();
    for (int c = 0; c < 2; ++c) {
      site["cameras"].push_back(CameraJson(rng, c == 0 ? "cam-a" : "cam-b", layout->cam[c].enu,
                                           (cam_seed + static_cast<std::uint32_t>(c)) & 0x7fffffffu,
                                           imperfect));
    }
    site["gcps"] = json::array();
    for (std::size_t i = 0; i < gcps.size(); ++i) {
      const Vec3& t = gcps[i].truth;
      json g = {{"id", "gcp-" + std::to_string(i + 1)}};
      if (imperfect) {  // RTK: 2 cm horizontal RMS (1.4 cm per axis), 2 cm vertical
        const Vec3 err(0.014 * std::clamp(rng.Normal(), -3.0, 3.0),
                       0.014 * std::clamp(rng.Normal(), -3.0, 3.0),
                       0.02 * std::clamp(rng.Normal(), -3.0, 3.0));
        g["enu"] = {Round(t.x() + err.x(), 1e-3), Round(t.y() + err.y(), 1e-3),
                    Round(t.z() + err.z(), 1e-3)};
        g["truth_enu"] = {t.x(), t.y(), t.z()};
      } else {
        g["enu"] = {t.x(), t.y(), t.z()};
      }
      site["gcps"].push_back(g);
    }
    site["landmarks"] = json::array();
    for (const LandmarkPlace& l : landmarks) {
      site["landmarks"].push_back({{"kind", l.kind},
                                   {"enu", {l.box.centre.x(), l.box.centre.y(), surface_up}},
                                   {"height_m", Round(l.box.top_up - surface_up, 0.01)},
                                   {"width_m", Round(2.0 * l.box.half_width, 1e-3)}});
    }
    site["appearance"] = {{"sun_azimuth_deg", 165.0},   {"sun_elevation_deg", 20.0},
                          {"fog_visibility_m", 8000.0}, {"noise_sigma", 2.0},
                          {"jpeg_quality", 85},         {"glare", false}};

    site["ice"] = json::array();
    json kinds = json::array();
    using namespace std::chrono;
    sys_days day = sys_days(year{2026} / November / 1) + days(rng.Int(0, 25));
    for (const Epoch& ep : Winter(rng, shore)) {
      json e = {{"from", FormatIsoTime(time_point_cast<Clock::duration>(day))},
                {"kind", ep.kind},
                {"surface", ep.surface},
                {"polygons", PolygonsJson(ep.polygons)},
                {"truth_area_m2", Round(ClippedArea(ep.polygons, waterline), 0.01)},
                {"appearance", DrawAppearance(rng, ep.surface, ep.polygons.empty())}};
      if (imperfect) {
        const double level = Round(rng.U(-0.5, 0.5), 1e-3);
        e["truth"] = {{"water_level_offset_m", level}};
        e["gauge_up_m"] = Round(surface_up + level + 0.005 * rng.Normal(), 0.01);
      }
      site["ice"].push_back(e);
      kinds.push_back(ep.kind + " (" + ep.surface + ")");
      day += days(rng.Int(6, 25));
    }
    site["generator"] = {
        {"seed", seed},
        {"version", 1},
        {"attempts", attempt + 1},
        {"layout", layout->opposite ? "opposite shores" : "one shore"},
        {"convex", shore.convex},
        {"across_m", Round(shore.across_m, 0.1)},
        {"baseline_m", Round((layout->cam[0].enu - layout->cam[1].enu).head<2>().norm(), 0.1)},
        {"survey_imperfections", imperfect},
        {"epochs", kinds}};
    return site;
  }
}

}  // namespace icewatch::sim
