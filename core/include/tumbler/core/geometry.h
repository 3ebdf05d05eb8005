#pragma once
// Tumbler geometry (paper Sec. II and Sec. V): the tumbler's wall radius r(z) about the
// rotation axis z, its volume, and — for a fill fraction f by volume — the flat free surface:
// its level h above the axis, its half width w, the flowing-layer length L(z) and the
// solid-body-rotation fraction tau/T(z) of a particle at the wall.
//
// Coordinates as in the paper: rotation axis z, equator z = 0, gravity along -y. A slice at
// axial position z is a disc of radius r(z); the bed fills it below the level y = h. (A tilted
// surface at the dynamic angle of repose beta through the axis-normal point at distance |h|
// gives the same chord and the same angles; we work with the horizontal one.)
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace tumbler {

enum class TumblerShape { kSphere, kDoubleCone, kCylinder };
const char* ToString(TumblerShape shape);  // "sphere" | "double-cone" | "cylinder"
// Accepts "sphere", "double-cone" (also "double_cone"), "cylinder"; false otherwise.
bool ParseTumblerShape(std::string_view text, TumblerShape* shape);

// A tumbler's shape and dimensions: the plain value a Tumbler is built from.
struct TumblerGeometry {
  TumblerShape shape = TumblerShape::kSphere;
  double diameter = 0.0;          // m; sphere diameter D, or cylinder diameter
  double equator_diameter = 0.0;  // m; double cone D_e (largest, at z = 0)
  double pole_diameter = 0.0;     // m; double cone D_p (at the flat endwalls z = +-W)
  double width = 0.0;             // m; TOTAL axial width: double cone 2W, cylinder length
  // Fields unused by the shape are ignored. Diameters/width > 0, D_p <= D_e.
  bool IsValid(std::string* why) const;
};

// An immutable tumbler shape, symmetric about z = 0.
class Tumbler {
 public:
  // Throws InputError ("<option>: expected ..., got ...") if !geometry.IsValid.
  explicit Tumbler(const TumblerGeometry& geometry);
  static Tumbler Sphere(double diameter);
  // r(z) = De/2 - (De - Dp)/2 * |z|/W for |z| <= W = width/2, flat endwalls at |z| = W.
  static Tumbler DoubleCone(double equator_diameter, double pole_diameter, double width);
  static Tumbler Cylinder(double diameter, double length);

  const TumblerGeometry& geometry() const { return geometry_; }
  TumblerShape shape() const { return geometry_.shape; }
  double half_width() const { return half_width_; }  // W (sphere: R), m; inside iff |z| <= W
  double max_radius() const { return max_radius_; }  // R (sphere), D_e/2, D/2; r(0), m
  // Wall radius r(z), m; 0 for |z| > W. (Sphere: sqrt(R^2 - z^2).)
  double Radius(double z) const;
  // Wall slope theta(z) in the meridional plane, relative to the axis: atan|dr/dz|, rad.
  // Double cone: atan((De - Dp)/(2W)) everywhere (paper Sec. V); sphere: asin(|z|/R);
  // cylinder: 0.
  double WallSlope(double z) const;
  double Volume() const;  // m^3
  // Volume of the tumbler below the plane y = h, m^3: the integral over z of the circular-
  // segment area A(r(z), h) (see SegmentArea). Monotone in h, 0 at h = -R, Volume() at h = R.
  double FilledVolume(double h) const;

 private:
  TumblerGeometry geometry_;
  double half_width_ = 0.0;
  double max_radius_ = 0.0;
};

// Area of the part of a disc of radius r below the line y = h (its centre at y = 0), m^2:
// A = r^2 acos(-h/r) + h sqrt(r^2 - h^2) for |h| < r; 0 for h <= -r; pi r^2 for h >= r.
double SegmentArea(double r, double h);

// Chord of the free surface y = h in the slice of radius r: 2 sqrt(r^2 - h^2), 0 if |h| >= r.
double ChordLength(double r, double h);

// Fraction of one rotation a particle fixed to the wall of a slice of radius r spends in the
// bed (solid-body rotation) between passes through the flowing layer (neglecting the time in
// the layer, paper Sec. II):
//   the wall points below y = h are those at angle alpha from the downward vertical with
//   -r cos(alpha) < h, i.e. |alpha| < acos(-h/r); the bed subtends phi = 2 acos(-h/r), so
//   tau/T = phi/(2 pi) = acos(-h/r)/pi = 1/2 + asin(h/r)/pi.
// For f < 50 % (h < 0) tau/T < 1/2 and falls toward 0 at the surface edge (r(z) -> |h|); for
// f > 50 % (h > 0) it is > 1/2 and rises toward 1. NOTE: the paper's Sec. II sentence "tau/T
// decreases (increases) with z/R for f > 50% (f < 50%)" has the two cases swapped.
// Returns 0 for h <= -r, 1 for h >= r (h != 0), and 1/2 for h = 0 (also at r = 0, the limit
// along a half-fill surface).
double TauOverT(double r, double h);

struct FreeSurfaceOptions {
  double fill = 0.3;         // fraction of the tumbler volume occupied by the bed, in (0, 1)
  std::size_t points = 101;  // profile points from z = -w to z = +w (>= 2)
  bool IsValid(std::string* why) const;
};

struct FreeSurfacePoint {
  double z = 0.0;               // m
  double radius = 0.0;          // r(z), m
  double flowing_length = 0.0;  // L(z) = 2 sqrt(r(z)^2 - h^2), m
  double tau_over_T = 0.0;      // 1/2 + asin(h/r(z))/pi
};

struct FreeSurface {
  double fill = 0.0;                      // as asked
  double level = 0.0;                     // h: free-surface height above the axis, m (< 0 for f < 1/2)
  double half_width = 0.0;                // w: the surface spans |z| <= w, m (w = W at the endwalls)
  bool reaches_endwalls = false;          // true when w = W (the surface meets the flat endwalls)
  double filled_volume = 0.0;             // FilledVolume(level), m^3
  double volume_error = 0.0;              // |FilledVolume(level) - fill*Volume()| / Volume()
  int iterations = 0;                     // root finder iterations
  std::vector<FreeSurfacePoint> profile;  // (points), z from -w to +w
};

// Solves FilledVolume(h) = fill * Volume() for h by bracketed root finding (TOMS 748 on
// [-R, R], where the filled volume is monotone), then w and the profile. Works for every
// 0 < fill < 1, including fill -> 0 and -> 1 and the double cone's kinks (the quadrature is
// split at z = 0 and at z = +-w). Throws InputError if !options.IsValid.
FreeSurface SolveFreeSurface(const Tumbler& tumbler, const FreeSurfaceOptions& options);

// The free-surface level h (m) that `fill` means in `tumbler`: SolveFreeSurface's level, without
// a profile (the one call every side makes: observers, passes, fill matching, the report).
double FreeSurfaceLevel(const Tumbler& tumbler, double fill);

// Half width w of a surface at level h: largest |z| <= W with r(z) >= |h| (0 if |h| >= R).
double SurfaceHalfWidth(const Tumbler& tumbler, double level);

}  // namespace tumbler
