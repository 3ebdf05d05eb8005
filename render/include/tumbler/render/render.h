#pragma once
// The renderer of the simulation side: DEM snapshots (tumbler::Frame: positions N x 3 in m in
// particle-id order, species 0 dark, 1 light (band), 2 tracer, -1 fixed wall particle, diameter
// N in m) -> the pictures the experiment takes, through the camera models of calibration/, each
// with its ground truth:
//
//  (a) wall view (WallRenderer): the camera below a spherical tumbler looking up through the
//      acrylic shell (calibration::WallCamera, two refractions; refraction can be switched off)
//      at the beads near the wall (centres within `visible_depth` bead diameters of the inner
//      wall). Each such bead is drawn on the inner wall as a disk centred at the radial
//      projection Q = Ri c/|c| of its centre c, of radius r (touching beads) or
//      sqrt(r^2 - (s - r)^2) for a bead whose centre lies s > r from the wall; overlapping
//      disks are composited front (smallest s) to back. Truth: the tracer's (z, phi) = its Q
//      and pixel = WallCamera::PixelFromWall(z, phi) (OpenCV pixel convention: the centre of the
//      top-left pixel is (0, 0)).
//  (b) top view (RenderTopView): a pinhole camera on the +y axis looking down (-y), image x
//      along +z (the rotation axis), image y along -x; spheres ray-cast (no refraction), the
//      shell's outline (a bright ring between the inner and outer silhouettes) so the rim can be
//      found. Truth: band centre/sigma from the true light/dark identity of every pixel.
//  (c) section (RenderSection): an orthographic photo of the cut plane x = x0 (image x along +z,
//      image y along -y): beads cut by the plane as disks of radius sqrt(r^2 - s^2), gelatin
//      between them inside the shell, the shell ring, and the true label mask (0 outside,
//      1 gelatin, 2 dark, 3 light; the tracer and wall particles count as dark).
//  (d) end view (RenderEndView): the bed along the rotation axis as a backlit silhouette, for the
//      dynamic angle of repose.
//
// Anti-aliasing is analytic: every pixel is one sample whose coverage by each disk/sphere edge
// is clamp(0.5 - signed distance in px, 0, 1), the distance converted to pixels with the local
// Jacobian of the view, so sub-pixel positions carry over into the image.
// Effects (shading, vignetting, blur, sensor noise) are each off unless asked; only what is
// asked for is computed.
// Spherical tumblers only (the wall camera model is a spherical shell): other shapes are an
// InputError in the callers.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/store.h"

namespace tumbler::render {

using Bgr = std::array<double, 3>;  // B, G, R in 0..255

// Colours (BGR, 0..255).
struct Palette {
  Bgr dark{60, 52, 48};      // species 0
  Bgr light{200, 212, 220};  // species 1 (the band)
  // Tracer k (the k-th species-2 particle in id order): tracers[k]; tracers beyond the list take
  // DefaultTracerColors()[k] (the first is red, 45, 55, 215).
  std::vector<Bgr> tracers;
  Bgr wall_bead{85, 85, 85};   // species -1 (fixed wall particles)
  Bgr gap{28, 28, 28};         // wall view: between the beads (the dark inside of the bed)
  Bgr background{30, 30, 35};  // outside the tumbler
  Bgr shell{95, 90, 85};       // top view: the empty inside of the shell; section: the shell ring
  Bgr rim{215, 215, 215};      // top view: the shell's edge between its silhouettes
  Bgr gelatin{70, 150, 200};   // section: gelatin (orange-ish)
  Bgr ColorOf(int species) const;
  Bgr TracerColor(int k) const;  // tracer k (0-based): tracers[k] if given, else the default k
};

// Eight tracer colours (BGR) far apart in hue at similar chroma, so `tumbler track` tells them
// apart after normalising lightness: red, green, blue, yellow, magenta, cyan, orange, violet.
const std::vector<Bgr>& DefaultTracerColors();

// Post effects, each off by default.
struct Effects {
  bool shading = false;      // beads as shaded spheres (brightness 0.55 + 0.45 cos) instead of flat
  double vignetting = 0.0;   // brightness x (1 - vignetting (rho / rho_corner)^2), in [0, 1)
  double blur_px = 0.0;      // Gaussian blur sigma, px (0 = off)
  double noise_sigma = 0.0;  // white Gaussian sensor noise per channel, 8-bit grey levels (0 = off)
  unsigned seed = 1;         // noise seed (frame k uses seed + k)
  bool IsValid(std::string* why) const;
};

// --- (a) wall view -----------------------------------------------------------------------------

struct WallViewOptions {
  calibration::WallCamera camera;  // intrinsics, pose, shell (inner radius = the tumbler's R)
  bool refraction = true;          // false: straight rays (the shell's indices set to 1)
  double visible_depth = 0.75;     // beads whose centre lies within this many diameters of the wall
  Effects effects;
  Palette palette;
  bool IsValid(std::string* why) const;
};

struct TracerTruth {
  int index = 0;          // tracer number k: the k-th species-2 particle in id order
  Bgr color{0, 0, 0};     // its colour in the picture (BGR)
  bool present = false;   // the frame has this tracer (species 2)
  bool visible = false;   // near the wall, mapped by the camera, centre inside the image
  std::int64_t id = -1;   // particle index
  double x = 0, y = 0;    // px (OpenCV convention), valid iff visible
  double z = 0, phi = 0;  // m, rad: the wall point of the tracer (radial projection), iff visible
  double depth = 0;       // m: distance of its centre from the inner wall
  // The centroid of the tracer's visible coverage in the rendered image (px) and its area (px^2):
  // where an ideal localiser puts it. It differs from (x, y) by the perspective bias of a disk
  // seen obliquely on the curved wall (zero straight above the camera, growing with the tilt and
  // the disk's size in pixels: ~0.1-0.3 px at the image edge for 5-10 px radii).
  double image_x = 0, image_y = 0, image_area = 0;
};

struct WallFrameStats {
  int beads_drawn = 0;  // disks on the wall in view
};

// Renders wall-camera frames. The pixel -> wall map is traced once at construction.
class WallRenderer {
 public:
  explicit WallRenderer(const WallViewOptions& options);  // InputError if !options.IsValid
  ~WallRenderer();
  WallRenderer(WallRenderer&&) noexcept;
  WallRenderer& operator=(WallRenderer&&) noexcept;

  // The camera the frames are rendered with (refraction off: indices 1); what `track` needs.
  const calibration::WallCamera& camera() const;
  // frame_index only seeds the noise. `truth`: the first tracer's; RenderAll's `truths`: every tracer's, in
  // tracer order (one entry per species-2 particle).
  calibration::Raster Render(const Frame& frame, std::int64_t frame_index, TracerTruth* truth = nullptr,
                             WallFrameStats* stats = nullptr) const;
  calibration::Raster RenderAll(const Frame& frame, std::int64_t frame_index, std::vector<TracerTruth>* truths,
                                WallFrameStats* stats = nullptr) const;
  // Pixels that see the wall (for tests and stats).
  std::int64_t wall_pixels() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// A wall camera for a sphere of inner radius Ri and shell thickness t: BelowSphere with the
// optical centre 1.2 x 2 Ri below the outer surface, an ideal pinhole of focal length
// 1.2 x width px (a patch of about 0.6 D across the image; a bead of d = D/20 is ~7 px in
// radius at 320 px width).
calibration::WallCamera DefaultWallCamera(double inner_radius, double thickness, int width, int height,
                                          double refractive_index = 1.49);

// --- (b) top view ------------------------------------------------------------------------------

struct TopViewRenderOptions {
  int width = 640, height = 480;                    // px
  double inner_radius = 0.02;                       // Ri, m
  double thickness = 0.003;                         // shell, m (the rim ring between the silhouettes)
  double camera_height = 0.0;                       // camera centre above the axis, m; 0 = 10 x 2 Ro
  double focal_px = 0.0;                            // 0 = the outer rim fills 90 % of the shorter image side
  std::array<double, 5> distortion{0, 0, 0, 0, 0};  // k1, k2, p1, p2, k3
  Effects effects;
  Palette palette;
  bool IsValid(std::string* why) const;
  calibration::Intrinsics MakeIntrinsics() const;  // resolved focal length, centre (w-1)/2, (h-1)/2
  double ResolvedCameraHeight() const;
};

struct TopTruth {
  bool band_found = false;                      // a Gaussian was fitted to the light fraction
  double center_m = 0, sigma_m = 0;             // along z, m (z of the visible bead surface points)
  double center_px = 0, sigma_px = 0;           // along image x, px
  double rim_cx = 0, rim_cy = 0, rim_r_px = 0;  // the outer silhouette (pinhole, no distortion), px
  double rim_diameter_m = 0;                    // 2 Ro: pass it as the band's rim diameter
  double camera_height_m = 0;
  double light_fraction = 0;                   // of the bead pixels
  double light_mean_m = 0, light_mean_px = 0;  // mean z (m) / image x (px) of the light bead pixels
                                               // (defined also when no Gaussian fits)
  std::int64_t bead_pixels = 0;
  std::string message;  // the fit's brief report
};

calibration::Raster RenderTopView(const Frame& frame, const TopViewRenderOptions& options, TopTruth* truth = nullptr);

// --- (c) section -------------------------------------------------------------------------------

struct SectionRenderOptions {
  int width = 640, height = 480;  // px
  double plane_x = 0.0;           // the cut plane x = plane_x, m
  double inner_radius = 0.02;     // Ri, m
  double thickness = 0.003;       // shell, m
  double px_per_m = 0.0;          // scale; 0 = the cut circle fills 92 % of the shorter side
  bool draw_shell = false;        // draw the cut shell ring (thickness); off: the gelatin block
                                  // taken out of the tumbler, as photographed in the paper
  Effects effects;
  Palette palette;
  bool IsValid(std::string* why) const;
};

struct SectionTruth {
  double cx = 0, cy = 0;  // centre of the cut circle (the axis), px
  double r_inner_px = 0, r_outer_px = 0;
  double px_per_m = 0;
  int disks_light = 0, disks_dark = 0;
  double fraction_light = 0, fraction_dark = 0, fraction_gelatin = 0;  // of the inside pixels (mask)
};

struct SectionRender {
  calibration::Raster image;   // BGR
  calibration::Raster labels;  // 1 channel: 0 outside, 1 gelatin, 2 dark, 3 light
  SectionTruth truth;
};

// The disks the plane cuts are sim::CutDisks (sim/section_cut.h), the same the simulated
// sections observer measures.
SectionRender RenderSection(const Frame& frame, const SectionRenderOptions& options);

// --- (d) end view ------------------------------------------------------------------------------

// The bed seen end on along the rotation axis, backlit: an orthographic view from +z (image x
// along +x, image y along -y), every bead a dark disk of its radius on a bright background (a
// silhouette, as a photo against a light box through a flat endwall or the sphere's pole shows
// it), optionally the shell's outline. The picture `tumbler repose` measures the free-surface
// angle on (imaging/repose.h); rotation about +z raises the bed toward the image right.
struct EndViewRenderOptions {
  int width = 640, height = 480;  // px
  double inner_radius = 0.02;     // Ri, m (the largest circle of the tumbler about its axis)
  double thickness = 0.003;       // shell, m (drawn with draw_shell)
  double px_per_m = 0.0;          // scale; 0 = the outer circle fills 92 % of the shorter side
  bool draw_shell = false;        // the shell's outline as a thin grey ring (off: bed only)
  Bgr background{235, 235, 235};
  Bgr bead{40, 38, 36};
  Bgr shell{150, 150, 150};
  Effects effects;
  bool IsValid(std::string* why) const;
};

struct EndTruth {
  double cx = 0, cy = 0;  // the axis, px
  double px_per_m = 0;
  int beads = 0;  // disks drawn (wall particles excluded)
};

calibration::Raster RenderEndView(const Frame& frame, const EndViewRenderOptions& options, EndTruth* truth = nullptr);

// The tracer (first species-2 particle), or -1.
std::int64_t FindTracer(const Frame& frame);
// All tracers (species-2 particles) in id order.
std::vector<std::int64_t> FindTracers(const Frame& frame);

}  // namespace tumbler::render
