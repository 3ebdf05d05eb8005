// `tumbler render`'s work (render_run.h): a run's snapshots through the renderers, each picture
// with its truth files, all written together.
#include "tumbler/render/render_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tumbler/calibration/raster.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/outputs.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/render/render.h"
#include "tumbler/render/video.h"
#include "tumbler/sim/free_surface.h"

namespace tumbler::render {
namespace {

// "R,G,B" (0..255 each) as BGR.
Bgr ParseRgb(const std::string& s) {
  auto bad = [&] {
    return InputError(fmt::format("--tracer-color: expected R,G,B (three numbers 0..255), got '{}'", s));
  };
  std::stringstream ss(s);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double x;
    try {
      x = std::stod(item, &used);
    } catch (const std::exception&) {
      throw bad();
    }
    if (used != item.size() || !(x >= 0 && x <= 255)) throw bad();
    v.push_back(x);
  }
  if (v.size() != 3) throw bad();
  return {v[2], v[1], v[0]};
}

// "A:B" (half-open), "A:" (to the end), ":B", "A" (one frame); negative counts from the end.
std::pair<std::int64_t, std::int64_t> ParseFrames(const std::string& s, std::int64_t n) {
  auto bad = [&] {
    return InputError(
        fmt::format("--frames: expected A:B, A: or A (snapshot indices, 0-based, B exclusive; the run "
                    "has {} frames), got '{}'",
                    n, s));
  };
  auto num = [&](const std::string& t, std::int64_t dflt) -> std::int64_t {
    if (t.empty()) return dflt;
    std::size_t used = 0;
    long long v;
    try {
      v = std::stoll(t, &used);
    } catch (const std::exception&) {
      throw bad();
    }
    if (used != t.size()) throw bad();
    return v < 0 ? n + v : v;
  };
  const std::size_t colon = s.find(':');
  std::int64_t a, b;
  if (colon == std::string::npos) {
    a = num(s, 0);
    b = a + 1;
  } else {
    a = num(s.substr(0, colon), 0);
    b = num(s.substr(colon + 1), n);
  }
  if (a < 0 || b > n || a >= b) throw bad();
  return {a, b};
}

std::string FormatName(const std::string& pattern, long long v) {
  char buf[4096];
  std::snprintf(buf, sizeof buf, pattern.c_str(), v);
  return buf;
}

Effects MakeEffects(const RenderRunOptions& a) {
  Effects e;
  e.shading = a.shading;
  e.noise_sigma = a.noise;
  e.blur_px = a.blur;
  e.vignetting = a.vignetting;
  e.seed = a.seed;
  std::string why;
  if (!e.IsValid(&why)) throw InputError("render: --" + why);
  return e;
}

nlohmann::json EffectsJson(const Effects& e, const RenderRunOptions& a) {
  return {{"shading", e.shading}, {"noise_sigma", e.noise_sigma},
          {"blur_px", e.blur_px}, {"vignetting", e.vignetting},
          {"seed", e.seed},       {"refraction", a.refraction == "on"}};
}

// The wall video's truth CSV: its comment and column lines.
std::string TruthCsvHeader(const std::string& run_name) {
  return "# frame, visible, x_px, y_px, z_m, phi_rad (tracer centre; pixel = PixelFromWall of it), image_x_px, "
         "image_y_px (centroid of the tracer's visible coverage in the frame: x, y plus the perspective bias of "
         "a disk on the curved wall), area_px2, tracer (k: the k-th tracer bead; one row per frame and tracer); "
         "rendered by tumbler render from " +
         run_name + "\nframe,visible,x,y,z,phi,image_x,image_y,area,tracer\n";
}

// Each tracer seen: its index, id, colour (RGB) and the frames it is visible in.
nlohmann::json TracersJson(const std::vector<TracerTruth>& tracer_info, const std::vector<int>& tracer_visible) {
  nlohmann::json tracers_json = nlohmann::json::array();
  for (std::size_t k = 0; k < tracer_info.size(); ++k) {
    const Bgr& c = tracer_info[k].color;
    tracers_json.push_back(
        {{"tracer", k}, {"id", tracer_info[k].id}, {"rgb", {c[2], c[1], c[0]}}, {"visible_frames", tracer_visible[k]}});
  }
  return tracers_json;
}

}  // namespace

// Refuses bad arguments and outputs that cannot be written, before anything is read.
void CheckRenderRunOptions(const RenderRunOptions& a) {
  if (a.view != "wall" && a.view != "top" && a.view != "section" && a.view != "end")
    throw InputError(fmt::format("--view: expected wall, top, section or end, got '{}'", a.view));
  if (a.refraction != "on" && a.refraction != "off")
    throw InputError(fmt::format("--refraction: expected on or off, got '{}'", a.refraction));
  if (a.width < 16 || a.height < 16 || a.width > 20000 || a.height > 20000)
    throw InputError(fmt::format("--width/--height: expected 16..20000 px, got {}x{}", a.width, a.height));
  if (!(a.thickness >= 0)) throw InputError("--shell-thickness: expected >= 0 (m)");
  if (!(a.shell_index >= 1)) throw InputError("--shell-index: expected a refractive index >= 1");
  MakeEffects(a);
  OutputSet outs;
  outs.inputs = {a.run, a.camera};
  if (a.view == "wall") {
    outs.files = {a.output, a.output + ".truth.csv", a.output + ".truth.json", a.output + ".wallcam.json"};
  } else if (a.output.find('%') == std::string::npos) {
    outs.files = {a.output, a.output + ".truth.json"};
    if (a.view == "section") outs.files.push_back(a.output + ".labels.png");
  }
  if (a.view == "wall" && a.output.find('%') != std::string::npos) outs.files.erase(outs.files.begin());
  CheckOutputs(outs);
}

namespace {

// One render command: the run, the frames chosen, what the renderers need, and what they
// made (files in one batch, warnings, the JSON summary).
struct RenderJob {
  explicit RenderJob(const RenderRunOptions& args) : a(args), effects(MakeEffects(args)), reader(args.run) {}

  void ReadRun();
  void ChooseFrames();
  void RenderWallVideo();
  void RenderStills();
  void RenderTop(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e);
  void RenderSectionImage(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e);
  void RenderEnd(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e);
  double WallFps() const;
  void Finish(std::chrono::steady_clock::time_point t0);
  void Progress(const std::string& line) const {
    if (a.progress) a.progress(line);
  }

  // Particles with a non-finite position cannot be drawn: said, not silently left out.
  Frame ReadFrame(std::int64_t i) {
    Frame f = reader.ReadFrame(static_cast<std::size_t>(i));
    if (const std::size_t bad = NonFiniteParticles(f); bad > 0 && bad_frames++ == 0)
      warnings.push_back(
          fmt::format("{}: snapshot {} holds {} particles with a non-finite position; they are not "
                      "drawn",
                      a.run, i, bad));
    return f;
  }
  template <class Fn>
  auto Timed(Fn&& fn) {
    const auto s = std::chrono::steady_clock::now();
    auto r = fn();
    render_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count();
    return r;
  }

  const RenderRunOptions& a;
  const Effects effects;
  const StoreReader reader;
  std::optional<TumblerKeys> keys;
  double diameter = 0, ri = 0;  // inner diameter and radius, m
  std::vector<std::int64_t> steps;
  std::vector<double> times;
  double start_step = 0, dt = 0;
  bool have_rot = false;  // rotations of the snapshots are known (rpm, dt, rotation start)
  std::vector<std::int64_t> frames;
  std::vector<double> frame_rot;
  nlohmann::json tumbler_json;
  std::vector<std::string> warnings;
  std::size_t bad_frames = 0;
  double render_seconds = 0;
  OutputBatch outputs;  // every file of the command appears at the end, or (an error) none
  nlohmann::json j;

  double RotationsOf(std::int64_t i) const {
    return have_rot ? (steps[static_cast<std::size_t>(i)] - start_step) * dt * keys->rpm / 60.0 : NAN;
  }
};

// The run's snapshots, tumbler keys (the inner diameter unless --diameter) and rotation clock.
void RenderJob::ReadRun() {
  if (!reader.has_snapshots() || reader.frame_count() == 0)
    throw InputError(a.run + ": /particles/all/position: no snapshots to render");
  const FileMeta& meta = reader.meta();
  try {
    keys = ReadTumblerKeys(meta);
  } catch (const InputError& e) {
    throw InputError(a.run + ": " + e.what());
  }
  diameter = a.diameter;
  if (diameter <= 0) {
    if (!keys)
      throw InputError(a.run + ": /meta has no tumbler keys (tumbler.shape, tumbler.diameter); give --diameter");
    if (keys->tumbler.shape != TumblerShape::kSphere)
      throw InputError(fmt::format("{}: /meta tumbler.shape: the renderer models spherical tumblers only, got {}",
                                   a.run, ToString(keys->tumbler.shape)));
    diameter = keys->tumbler.diameter;
  }
  if (!(diameter > 0)) throw InputError(a.run + ": /meta tumbler.diameter: expected > 0 (m); or give --diameter");
  ri = 0.5 * diameter;
  steps = reader.steps();
  times = reader.times();
  // Rotations of each snapshot (needs the run's rotation start, dt and rpm).
  auto meta_num = [&](const char* key, double* v) {
    const auto it = meta.extra.find(key);
    if (it == meta.extra.end()) return false;
    const std::optional<double> x = it->second.Number();
    if (!x) return false;
    *v = *x;
    return true;
  };
  have_rot = keys && keys->rpm > 0 && meta_num("rotation_start_step", &start_step) && meta_num("dt", &dt);
  tumbler_json = {{"shape", "sphere"}, {"inner_diameter_m", diameter}, {"shell_thickness_m", a.thickness}};
  if (keys) {
    tumbler_json["fill"] = keys->fill;
    tumbler_json["rpm"] = keys->rpm;
    tumbler_json["particle_diameter_m"] = keys->particle_diameter;
    if (keys->band_z1) tumbler_json["band_z1_m"] = *keys->band_z1;
    if (keys->band_z2) tumbler_json["band_z2_m"] = *keys->band_z2;
  }
}

// The snapshots to render: the nearest to each --rotations value, or --frames A:B, or by
// default all (wall) or the last (top, section).
void RenderJob::ChooseFrames() {
  const std::int64_t n = static_cast<std::int64_t>(reader.frame_count());
  if (!a.rotations.empty()) {
    if (!a.frames.empty()) throw InputError("--frames and --rotations: give one of them");
    if (!have_rot)
      throw InputError(a.run +
                       ": /meta lacks rotation_start_step, dt or tumbler.rpm: use --frames instead of --rotations");
    for (double want : a.rotations) {
      std::int64_t best = 0;
      for (std::int64_t i = 1; i < n; ++i)
        if (std::abs(RotationsOf(i) - want) < std::abs(RotationsOf(best) - want)) best = i;
      const double spacing = n > 1 ? std::abs(RotationsOf(std::min<std::int64_t>(n - 1, best + 1)) -
                                              RotationsOf(std::max<std::int64_t>(0, best - 1)))
                                   : 0.0;
      if (std::abs(RotationsOf(best) - want) > std::max(0.05, spacing))
        throw InputError(fmt::format("--rotations: no snapshot near {} rotations (the run covers {:.3g} to {:.3g})",
                                     want, RotationsOf(0), RotationsOf(n - 1)));
      frames.push_back(best);
      frame_rot.push_back(want);
    }
    return;
  }
  const auto [fa, fb] = a.frames.empty() ? (a.view == "wall" ? std::pair<std::int64_t, std::int64_t>{0, n}
                                                             : std::pair<std::int64_t, std::int64_t>{n - 1, n})
                                         : ParseFrames(a.frames, n);
  for (std::int64_t i = fa; i < fb; ++i) {
    frames.push_back(i);
    frame_rot.push_back(RotationsOf(i));
  }
}

// --fps, or the snapshots' median interval (rounded to a whole rate within 0.05 %), or 30.
double RenderJob::WallFps() const {
  double fps = a.fps;
  if (fps > 0) return fps;
  fps = 30.0;
  if (times.size() > 1) {
    std::vector<double> dts;
    for (std::size_t i = 1; i < times.size(); ++i) dts.push_back(times[i] - times[i - 1]);
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    if (dts[dts.size() / 2] > 0) fps = 1.0 / dts[dts.size() / 2];
    // Snapshot intervals are whole steps: 1/30 s at dt = 1e-5 s is 3333 steps (30.003 /s).
    if (std::abs(fps - std::round(fps)) < 5e-4 * fps) fps = std::round(fps);
  }
  return fps;
}

// The wall camera's video of the frames, with the tracers' truth per frame (CSV), the truth
// JSON and the camera.
void RenderJob::RenderWallVideo() {
  calibration::WallCamera cam;
  if (!a.camera.empty()) {
    cam = calibration::LoadWallCamera(a.camera);
    if (std::abs(cam.shell().inner_radius - ri) > 1e-6 * ri)
      Progress(fmt::format("render: warning: {} has shell inner radius {} m, the run's tumbler {} m", a.camera,
                           cam.shell().inner_radius, ri));
  } else {
    cam = DefaultWallCamera(ri, a.thickness, a.width, a.height, a.shell_index);
  }
  WallViewOptions wo;
  for (const std::string& c : a.tracer_colors) wo.palette.tracers.push_back(ParseRgb(c));
  wo.camera = cam;
  wo.refraction = a.refraction == "on";
  wo.visible_depth = a.visible_depth;
  wo.effects = effects;
  std::string why;
  if (!wo.IsValid(&why)) throw InputError("render: " + why);
  const double fps = WallFps();
  Progress(fmt::format("render: tracing the wall camera's {}x{} pixels through the shell", cam.intrinsics().width,
                       cam.intrinsics().height));
  const WallRenderer renderer(wo);
  VideoOutput video(a.output, fps, cam.intrinsics().width, cam.intrinsics().height);
  const std::string run_name = std::filesystem::path(a.run).filename().string();
  std::ostringstream csv;
  csv << TruthCsvHeader(run_name);
  int visible = 0;
  std::int64_t tracer_id = -1;
  std::vector<TracerTruth> tracer_info;  // index, id, colour of each tracer seen in a frame
  std::vector<int> tracer_visible;
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const Frame f = ReadFrame(frames[k]);
    std::vector<TracerTruth> ts;
    const calibration::Raster img = Timed([&] { return renderer.RenderAll(f, static_cast<std::int64_t>(k), &ts); });
    video.Write(img);
    if (!ts.empty()) tracer_id = ts.front().id;
    if (ts.size() > tracer_info.size()) {
      tracer_info = ts;
      tracer_visible.resize(ts.size(), 0);
    }
    for (const TracerTruth& t : ts) {
      visible += t.visible && t.index == 0;
      tracer_visible[static_cast<std::size_t>(t.index)] += t.visible;
      csv << k << ',' << (t.visible ? 1 : 0) << ','
          << fmt::format("{:.6f},{:.6f},{:.9g},{:.9g},{:.6f},{:.6f},{:.3f},{}", t.visible ? t.x : 0.0,
                         t.visible ? t.y : 0.0, t.visible ? t.z : 0.0, t.visible ? t.phi : 0.0,
                         t.image_area > 0 ? t.image_x : 0.0, t.image_area > 0 ? t.image_y : 0.0, t.image_area, t.index)
          << '\n';
    }
    if ((k + 1) % 100 == 0) Progress(fmt::format("render: {}/{} frames", k + 1, frames.size()));
  }
  const nlohmann::json tracers_json = TracersJson(tracer_info, tracer_visible);
  const std::string truth_csv = a.output + ".truth.csv", truth_json = a.output + ".truth.json",
                    wallcam = a.output + ".wallcam.json";
  const Bgr first = wo.palette.TracerColor(0);
  nlohmann::json tj = {{"generator", "tumbler render --view wall"},
                       {"run", run_name},
                       {"frames", frames.size()},
                       {"first_snapshot", frames.front()},
                       {"last_snapshot", frames.back()},
                       {"fps", fps},
                       {"width", cam.intrinsics().width},
                       {"height", cam.intrinsics().height},
                       {"tracer_id", tracer_id},
                       {"visible_frames", visible},
                       {"tracer_rgb", {first[2], first[1], first[0]}},
                       {"tracers", tracers_json},
                       {"visible_depth_diameters", a.visible_depth},
                       {"tumbler", tumbler_json},
                       {"effects", EffectsJson(effects, a)},
                       {"wall_camera", wallcam},
                       {"truth_csv", truth_csv}};
  if (keys) {
    tj["rpm"] = keys->rpm;
    tj["fill"] = keys->fill;
    tj["inner_diameter_m"] = diameter;
    tj["bead_diameter_m"] = keys->particle_diameter;
  }
  outputs.Add(wallcam, calibration::WallCameraToJson(renderer.camera()) + "\n");
  outputs.Add(truth_csv, csv.str());
  outputs.Add(truth_json, tj.dump(2) + "\n");
  video.Commit();  // checks that every frame reached the file
  j["output"] = a.output;
  j["codec"] = video.codec();
  j["lossless"] = video.lossless();
  j["fps"] = fps;
  j["width"] = cam.intrinsics().width;
  j["height"] = cam.intrinsics().height;
  j["visible_frames"] = visible;
  j["tracer_id"] = tracer_id;
  j["tracers"] = tracers_json;
  j["wall_camera"] = wallcam;
  j["truth_csv"] = truth_csv;
  j["truth_json"] = truth_json;
  j["wall_pixels"] = renderer.wall_pixels();
}

// One top view (camera above the free surface) with the band's truth.
void RenderJob::RenderTop(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e) {
  TopViewRenderOptions to;
  to.width = a.width;
  to.height = a.height;
  to.inner_radius = ri;
  to.thickness = a.thickness;
  to.camera_height = a.camera_height;
  to.effects = effects;
  if (!a.camera.empty()) {
    const calibration::Intrinsics k0 = calibration::LoadIntrinsics(a.camera);
    to.width = k0.width;
    to.height = k0.height;
    to.focal_px = k0.fx;
    to.distortion = k0.distortion;
  }
  std::string why;
  if (!to.IsValid(&why)) throw InputError("render: " + why);
  TopTruth t;
  const calibration::Raster img = Timed([&] { return RenderTopView(f, to, &t); });
  outputs.Add(file, EncodeImage(img, file));
  tj["axis"] = "x";
  tj["band_found"] = t.band_found;
  tj["band_center_m"] = t.center_m;
  tj["band_sigma_m"] = t.sigma_m;
  tj["band_center_px"] = t.center_px;
  tj["band_sigma_px"] = t.sigma_px;
  tj["rim"] = {{"cx", t.rim_cx}, {"cy", t.rim_cy}, {"r", t.rim_r_px}};
  tj["rim_diameter_m"] = t.rim_diameter_m;
  tj["camera_height_m"] = t.camera_height_m;
  tj["focal_px"] = to.MakeIntrinsics().fx;
  tj["light_fraction"] = t.light_fraction;
  tj["light_mean_z_m"] = t.light_mean_m;
  tj["light_mean_px"] = t.light_mean_px;
  tj["message"] = t.message;
  e["band_center_m"] = t.center_m;
  e["band_center_px"] = t.center_px;
  e["band_found"] = t.band_found;
  e["rim_diameter_m"] = t.rim_diameter_m;
}

// One cross section at --plane-x with its label image and the class fractions.
void RenderJob::RenderSectionImage(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e) {
  SectionRenderOptions so;
  so.width = a.width;
  so.height = a.height;
  so.plane_x = a.plane_x;
  so.inner_radius = ri;
  so.thickness = a.thickness;
  so.effects = effects;
  std::string why;
  if (!so.IsValid(&why)) throw InputError("render: --" + why);
  const SectionRender s = Timed([&] { return RenderSection(f, so); });
  const std::string labels = file + ".labels.png";
  outputs.Add(file, EncodeImage(s.image, file));
  outputs.Add(labels, calibration::EncodePng(s.labels, labels));
  tj["plane_x_m"] = a.plane_x;
  tj["labels"] = labels;
  tj["label_values"] = {{"outside", 0}, {"gelatin", 1}, {"dark", 2}, {"light", 3}};
  tj["circle"] = {{"cx", s.truth.cx}, {"cy", s.truth.cy}, {"r", s.truth.r_inner_px}, {"r_outer", s.truth.r_outer_px}};
  tj["cut_diameter_m"] = 2 * std::sqrt(ri * ri - a.plane_x * a.plane_x);
  tj["px_per_m"] = s.truth.px_per_m;
  tj["disks"] = {{"light", s.truth.disks_light}, {"dark", s.truth.disks_dark}};
  tj["fractions"] = {
      {"light", s.truth.fraction_light}, {"dark", s.truth.fraction_dark}, {"gelatin", s.truth.fraction_gelatin}};
  e["labels"] = labels;
  e["fractions"] = tj["fractions"];
  e["cut_diameter_m"] = tj["cut_diameter_m"];
}

// One end view (the bed along the axis, backlit) with the free-surface angle the simulation's own
// observer measures on this snapshot (sim/free_surface.h FitFreeSurface).
void RenderJob::RenderEnd(const Frame& f, const std::string& file, nlohmann::json& tj, nlohmann::json& e) {
  EndViewRenderOptions eo;
  eo.width = a.width;
  eo.height = a.height;
  eo.inner_radius = ri;
  eo.thickness = a.thickness;
  eo.effects = effects;
  std::string why;
  if (!eo.IsValid(&why)) throw InputError("render: " + why);
  EndTruth t;
  const calibration::Raster img = Timed([&] { return RenderEndView(f, eo, &t); });
  outputs.Add(file, EncodeImage(img, file));
  tj["axis"] = {{"cx", t.cx}, {"cy", t.cy}};
  tj["px_per_m"] = t.px_per_m;
  tj["beads"] = t.beads;
  tj["rises"] = "right";  // rotation about +z seen from +z
  nlohmann::json angle = nullptr;
  if (keys && keys->fill > 0 && keys->fill < 1 && keys->particle_diameter > 0 && keys->rpm != 0 &&
      std::isfinite(keys->rpm)) {
    // The free-surface observer's own fit (sim/free_surface.h), on its level for the fill.
    sim::FreeSurfaceFitOptions fo;
    fo.tumbler = keys->tumbler;
    fo.particle_diameter = keys->particle_diameter;
    fo.level = FreeSurfaceLevel(Tumbler(keys->tumbler), keys->fill);
    const sim::FreeSurfaceFit fit = sim::FitFreeSurface(f.view(), fo);
    if (fit.ok) angle = (keys->rpm < 0 ? -1.0 : 1.0) * fit.angle;
  }
  tj["repose_angle_rad"] = angle;  // null: no fit, or no tumbler keys
  e["repose_angle_rad"] = angle;
}

// Top views, sections or end views, one image (and truth JSON) per frame.
void RenderJob::RenderStills() {
  const bool many = frames.size() > 1;
  if (many && a.output.find('%') == std::string::npos)
    throw InputError(
        fmt::format("-o {}: several frames need a printf pattern such as top_%03d.png "
                    "(filled with the rotation number with --rotations, else the frame index)",
                    a.output));
  nlohmann::json images = nlohmann::json::array();
  for (std::size_t k = 0; k < frames.size(); ++k) {
    const long long number = !a.rotations.empty() ? std::llround(frame_rot[k]) : frames[k];
    const std::string file = many || a.output.find('%') != std::string::npos ? FormatName(a.output, number) : a.output;
    const Frame f = ReadFrame(frames[k]);
    nlohmann::json e = {{"file", file},
                        {"snapshot", frames[k]},
                        {"time", times[frames[k]]},
                        {"rotations", std::isfinite(frame_rot[k]) ? nlohmann::json(frame_rot[k]) : nlohmann::json()}};
    nlohmann::json tj = {{"generator", "tumbler render --view " + a.view},
                         {"run", std::filesystem::path(a.run).filename().string()},
                         {"image", file},
                         {"snapshot", frames[k]},
                         {"time", times[frames[k]]},
                         {"rotations", e["rotations"]},
                         {"tumbler", tumbler_json},
                         {"effects", EffectsJson(effects, a)}};
    if (a.view == "top")
      RenderTop(f, file, tj, e);
    else if (a.view == "end")
      RenderEnd(f, file, tj, e);
    else
      RenderSectionImage(f, file, tj, e);
    const std::string truth = file + ".truth.json";
    outputs.Add(truth, tj.dump(2) + "\n");
    e["truth_json"] = truth;
    images.push_back(e);
    if (a.on_image) a.on_image(file, frames[k]);
  }
  j["images"] = images;
}

// Every file in place; the warnings and timings into the summary.
void RenderJob::Finish(std::chrono::steady_clock::time_point t0) {
  outputs.Commit();
  if (bad_frames > 1)
    warnings.push_back(fmt::format("{}: {} snapshots hold particles with a non-finite position", a.run, bad_frames));
  j["warnings"] = warnings;
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  j["seconds"] = wall;
  j["ms_per_frame"] = frames.empty() ? 0.0 : 1e3 * render_seconds / frames.size();
}

}  // namespace

nlohmann::json RenderRun(const RenderRunOptions& a) {
  CheckRenderRunOptions(a);
  RenderJob job(a);
  job.ReadRun();
  job.ChooseFrames();
  job.j["view"] = a.view;
  job.j["run"] = a.run;
  job.j["frames"] = static_cast<std::int64_t>(job.frames.size());
  job.j["effects"] = EffectsJson(job.effects, a);
  const auto t0 = std::chrono::steady_clock::now();
  if (a.view == "wall")
    job.RenderWallVideo();
  else
    job.RenderStills();
  job.Finish(t0);
  return job.j;
}

}  // namespace tumbler::render
