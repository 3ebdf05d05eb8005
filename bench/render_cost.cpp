// render_cost: the renderer's cost per frame next to a truth check of each view,
// in one table. Scenes: a settled-looking bed (FCC lattice of touching beads below the fill level
// of a sphere, a band of light beads, one tracer at the wall below the camera) for the paper's
// D = 4 cm / d = 2 mm and D = 14 cm / d = 3 mm tumblers.
//  - wall: WallRenderer (the pixel -> wall map is traced once: "setup"), per frame; error = the
//    tracer's perspective bias |coverage centroid - PixelFromWall| in px (what an ideal localiser
//    sees vs the camera-model truth);
//  - top: RenderTopView; error = |rim radius found by calibration::FindOutline - true silhouette| px;
//  - section: RenderSection at x = 0; error = light label pixels vs sum of pi rho^2 (closed form), %.
// Times are process CPU time (the machine may be shared), single thread.
// --json FILE writes the knob file (docs/formats.md): per view, the image size against CPU time
// per frame, next to one engine step of the same bed (the reference: a frame is rendered per
// snapshot, an engine step runs every dt).
// Usage: render_cost [--quick] [--json FILE]
#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <time.h>

#include "cpu_clock.h"
#include "dem_scene.h"
#include "knob_file.h"
#include "tumbler/calibration/outline.h"
#include "tumbler/core/geometry.h"
#include "tumbler/render/render.h"
#include "tumbler/sim/section_cut.h"

namespace {

using namespace tumbler;
using tumbler::bench::CpuSeconds;

Frame Bed(double ri, double d, double fill, double band_z1, double band_z2) {
  const double h = SolveFreeSurface(Tumbler::Sphere(2 * ri), FreeSurfaceOptions{fill, 2}).level;
  const double a = d / std::sqrt(2.0);  // FCC: nearest neighbours at d
  const int n = static_cast<int>(std::ceil(ri / a)) + 1;
  Frame f;
  std::size_t tracer = 0;
  double best = 1e9;
  for (int i = -n; i <= n; ++i)
    for (int j = -n; j <= n; ++j)
      for (int k = -n; k <= n; ++k) {
        if ((i + j + k) & 1) continue;
        const double x = i * a, y = j * a, z = k * a;
        if (y > h || x * x + y * y + z * z > (ri - 0.5 * d) * (ri - 0.5 * d)) continue;
        f.position.insert(f.position.end(), {x, y, z});
        f.diameter.push_back(d);
        f.species.push_back(z > band_z1 && z < band_z2 ? 1 : 0);
        // The tracer: the bead nearest the wall point at z = 0.15 Ri, phi = 0.2 (off the image centre).
        const double zt = 0.15 * ri, rt = std::sqrt((ri - 0.5 * d) * (ri - 0.5 * d) - zt * zt);
        const double s = std::hypot(x - rt * std::sin(0.2), y + rt * std::cos(0.2), z - zt);
        if (s < best) {
          best = s;
          tracer = f.species.size() - 1;
        }
      }
  f.species[tracer] = 2;
  {  // put it exactly on the wall there (touching), so the wall camera sees it
    const double zt = 0.15 * ri, rt = std::sqrt((ri - 0.5 * d) * (ri - 0.5 * d) - zt * zt);
    f.position[3 * tracer] = rt * std::sin(0.2);
    f.position[3 * tracer + 1] = -rt * std::cos(0.2);
    f.position[3 * tracer + 2] = zt;
  }
  return f;
}

struct Row {
  std::string view, scene, image;
  std::size_t particles;
  double setup_ms, ms, error;
  std::string error_unit;
  int width = 0;
};

// The wall view: CPU per frame, and the tracer's perspective bias (coverage centroid against the camera-model point).
Row WallRow(const Frame& f, const char* scene, double ri, const std::string& img, int w, int h, int reps) {
  render::WallViewOptions o;
  o.camera = render::DefaultWallCamera(ri, 0.003, w, h);
  double t0 = CpuSeconds();
  const render::WallRenderer r(o);
  const double setup = CpuSeconds() - t0;
  render::TracerTruth t;
  t0 = CpuSeconds();
  for (int k = 0; k < reps; ++k) r.Render(f, k, &t);
  const double ms = 1e3 * (CpuSeconds() - t0) / reps;
  const double err = t.visible ? std::hypot(t.image_x - t.x, t.image_y - t.y) : NAN;
  return Row{"wall", scene, img, f.particles(), 1e3 * setup, ms, err, "px bias", w};
}

// The top view: CPU per frame, and the rim radius found against the true silhouette.
Row TopRow(const Frame& f, const char* scene, double ri, const std::string& img, int w, int h, int reps) {
  render::TopViewRenderOptions o;
  o.width = w;
  o.height = h;
  o.inner_radius = ri;
  render::TopTruth t;
  const double t0 = CpuSeconds();
  calibration::Raster im;
  for (int k = 0; k < reps; ++k) im = render::RenderTopView(f, o, &t);
  const double ms = 1e3 * (CpuSeconds() - t0) / reps;
  const calibration::Outline out = calibration::FindOutline(im, {});
  return Row{"top", scene, img, f.particles(), 0.0, ms, std::abs(out.circle.r - t.rim_r_px), "px rim", w};
}

// The section view: CPU per frame, and the light area against the closed form of the cut disks.
Row SectionRow(const Frame& f, const char* scene, double ri, const std::string& img, int w, int h, int reps) {
  render::SectionRenderOptions o;
  o.width = w;
  o.height = h;
  o.inner_radius = ri;
  const double t0 = CpuSeconds();
  render::SectionRender sr;
  for (int k = 0; k < reps; ++k) sr = render::RenderSection(f, o);
  const double ms = 1e3 * (CpuSeconds() - t0) / reps;
  double area = 0;
  for (const sim::SectionDisk& c : sim::CutDisks(f.view(), 0.0, 0.0, true))
    if (c.species == 1) area += std::numbers::pi * c.radius * c.radius * sr.truth.px_per_m * sr.truth.px_per_m;
  std::int64_t light = 0;
  for (std::uint8_t v : sr.labels.data) light += v == 3;
  return Row{"section", scene, img, f.particles(), 0.0, ms, 100.0 * (light - area) / area, "% light area", w};
}

}  // namespace

int main(int argc, char** argv) {
  bool quick = false;
  std::string json_path;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--quick"))
      quick = true;
    else if (!std::strcmp(argv[a], "--json") && a + 1 < argc)
      json_path = argv[++a];
    else {
      std::fprintf(stderr, "usage: render_cost [--quick] [--json FILE]\n");
      return 2;
    }
  }
  const int reps = quick ? 1 : 3;
  struct Scene {
    const char* name;
    double ri, d;
  };
  std::vector<Scene> scenes = {{"D=4cm d=2mm", 0.02, 0.002}, {"D=14cm d=3mm", 0.07, 0.003}};
  if (quick) scenes.resize(1);
  std::vector<Row> rows;
  std::vector<double> step_s;
  for (const Scene& s : scenes) {
    const Frame f = Bed(s.ri, s.d, 0.3, -0.2 * s.ri, -0.05 * s.ri);
    step_s.push_back(::bench::EngineStepCpuSeconds(2 * s.ri));
    for (const auto& [w, h] : std::vector<std::pair<int, int>>{{320, 240}, {640, 480}, {1280, 960}}) {
      const std::string img = std::to_string(w) + "x" + std::to_string(h);
      rows.push_back(WallRow(f, s.name, s.ri, img, w, h, reps));
      rows.push_back(TopRow(f, s.name, s.ri, img, w, h, reps));
      rows.push_back(SectionRow(f, s.name, s.ri, img, w, h, reps));
    }
  }
  std::printf("render_cost: renderer cost per frame (process CPU time, 1 thread) and a truth check per view\n");
  std::printf(
      "| view    | scene         | image   | particles | setup ms | ms/frame | frames/s | error      | error is      "
      "|\n");
  std::printf(
      "|---------|---------------|---------|-----------|----------|----------|----------|------------|---------------|"
      "\n");
  for (const Row& r : rows)
    std::printf("| %-7s | %-13s | %-7s | %9zu | %8.1f | %8.2f | %8.1f | %10.4f | %-13s |\n", r.view.c_str(),
                r.scene.c_str(), r.image.c_str(), r.particles, r.setup_ms, r.ms, 1e3 / r.ms, r.error,
                r.error_unit.c_str());
  for (std::size_t i = 0; i < scenes.size(); ++i)
    std::printf("engine step, settled bed of %d beads in D = %.0f cm, f = 30 %%, 1 thread: %.3f ms\n",
                ::bench::BedCount(2 * scenes[i].ri, 0.30), 200 * scenes[i].ri, 1e3 * step_s[i]);
  if (json_path.empty()) return 0;
  // The knob file: the first scene (the main job's tumbler), one knob per view.
  const Scene& s0 = scenes.front();
  tumbler::bench::KnobFile file(
      "render_cost",
      fmt::format("{} ({} beads, FCC bed below the f = 30 % level), 1 thread, "
                  "CPU time; the reference: one engine step of a settled bed of {} "
                  "beads in the same sphere (dt = t_c/10, 30 rpm)",
                  s0.name, rows.empty() ? 0 : rows.front().particles, ::bench::BedCount(2 * s0.ri, 0.30)));
  const tumbler::bench::KnobTime time{"CPU time per frame", "s"};
  struct ViewSpec {
    const char* view;
    const char* name;
    const char* metric;
    const char* unit;
  };
  for (const ViewSpec& v : {ViewSpec{"wall", "wall view (video frame): image width",
                                     "perspective bias of the tracer: |coverage centroid - camera-model point|", "px"},
                            ViewSpec{"top", "top view: image width", "|rim radius found - true silhouette|", "px"},
                            ViewSpec{"section", "section view: image width", "light area vs the closed form", "%"}}) {
    auto& k = file.Add(v.view, v.name, "px", time);
    k.AddMetric("error", v.metric, v.unit);
    for (const Row& r : rows) {
      if (r.view != v.view || r.scene != s0.name) continue;
      auto& row = k.Row(r.image, 1e-3 * r.ms).Set("error", std::abs(r.error)).Extra("frames_per_s", 1e3 / r.ms);
      if (r.setup_ms > 0) row.Extra("setup_s", 1e-3 * r.setup_ms);
      if (r.width == 640) row.Default().Note("tumbler render's --width/--height");
    }
    k.Row("one engine step", step_s.front()).Reference();
  }
  return file.Write(json_path) ? 0 : 2;
}
