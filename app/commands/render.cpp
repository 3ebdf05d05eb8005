// `tumbler render RUN.h5 --view wall|top|section|end [--frames A:B | --rotations LIST] [--camera CAM.json]
//  [--width W --height H] [--plane-x X] [--noise SIGMA] [--blur PX] [--vignetting V] [--shading]
//  [--refraction on|off] -o OUT --json`: synthetic pictures of a run's snapshots through the
// calibration camera models, each with its ground truth beside it (render/render_run.h says which
// files each view writes).
#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/render/render_run.h"

namespace tumbler::app {
namespace {

int RunRender(render::RenderRunOptions a, const GlobalFlags& flags) {
  a.progress = [&flags](const std::string& line) { PrintProgress(flags, line); };
  if (!flags.json)
    a.on_image = [](const std::string& file, std::int64_t snapshot) {
      std::printf("%s (snapshot %lld)\n", file.c_str(), static_cast<long long>(snapshot));
    };
  const nlohmann::json j = render::RenderRun(a);
  for (const auto& w : j["warnings"])
    std::fprintf(stderr, "tumbler render: warning: %s\n", w.get<std::string>().c_str());
  if (flags.json) {
    PrintJson(j);
  } else if (a.view == "wall") {
    std::printf("%s: %zu frames (%s, %.3g fps), tracer visible in %d; %.1f ms/frame; truth %s, camera %s\n",
                a.output.c_str(), static_cast<std::size_t>(j["frames"].get<std::int64_t>()),
                j["codec"].get<std::string>().c_str(), j["fps"].get<double>(), j["visible_frames"].get<int>(),
                j["ms_per_frame"].get<double>(), j["truth_csv"].get<std::string>().c_str(),
                j["wall_camera"].get<std::string>().c_str());
  }
  return 0;
}

}  // namespace

Action AttachRender(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<render::RenderRunOptions>();
  cmd.add_option("run", a->run, "Simulation store with snapshots (RUN.h5 from tumbler sim)")->required();
  cmd.add_option("--view", a->view,
                 "wall (camera below, through the shell: video), top (free surface from above), "
                 "section (gelatin cut at --plane-x) or end (the bed along the axis, backlit: for `tumbler repose`)")
      ->required();
  cmd.add_option("--frames", a->frames,
                 "Snapshot indices A:B (0-based, B exclusive; A: to the end; A one frame); "
                 "default: all (wall) or the last (top, section)");
  cmd.add_option("--rotations", a->rotations,
                 "Rotation counts (1) of the snapshots to render (top, section), "
                 "e.g. 0,1,2,5,10")
      ->delimiter(',');
  cmd.add_option("--camera", a->camera,
                 "wall: WALLCAM.json (intrinsics px, pose m, shell m); top: CALIB.json "
                 "intrinsics (px). Default wall camera: below the sphere, see OUT.wallcam.json");
  cmd.add_option("--width", a->width, "Image width, px (ignored with --camera)")->capture_default_str();
  cmd.add_option("--height", a->height, "Image height, px (ignored with --camera)")->capture_default_str();
  cmd.add_option("--plane-x", a->plane_x, "section: x offset of the cut plane, m")->capture_default_str();
  cmd.add_option("--noise", a->noise, "Sensor noise sigma per channel, 8-bit grey levels (0 = off)")
      ->capture_default_str();
  cmd.add_option("--blur", a->blur, "Gaussian blur sigma, px (0 = off)")->capture_default_str();
  cmd.add_option("--vignetting", a->vignetting, "Brightness loss at the image corners, fraction in [0, 1) (0 = off)")
      ->capture_default_str();
  cmd.add_flag("--shading", a->shading, "Beads as shaded spheres (default flat colours)");
  cmd.add_option("--refraction", a->refraction, "wall: refraction through the shell, on or off")->capture_default_str();
  cmd.add_option("--diameter", a->diameter, "Sphere inner diameter, m (default: /meta tumbler.diameter)");
  cmd.add_option("--shell-thickness", a->thickness, "Shell (acrylic) thickness, m")->capture_default_str();
  cmd.add_option("--shell-index", a->shell_index, "Shell refractive index (1) of the default wall camera")
      ->capture_default_str();
  cmd.add_option("--camera-height", a->camera_height,
                 "top: camera centre above the axis, m (0 = 20 x the outer radius)")
      ->capture_default_str();
  cmd.add_option(
      "--fps", a->fps,
      "wall: video frame rate, frames/s (default: from the snapshot times, rounded to a whole number within 0.05 %)");
  cmd.add_option("--visible-depth", a->visible_depth,
                 "wall: beads with centres within this many diameters (1) of "
                 "the wall are seen")
      ->capture_default_str();
  cmd.add_option("--seed", a->seed, "Noise seed (integer)")->capture_default_str();
  cmd.add_option("--tracer-color", a->tracer_colors,
                 "wall: colour R,G,B (0..255) of the next tracer bead (repeat: tracer 0, 1, ... in id order); "
                 "tracers without one take red, green, blue, yellow, magenta, cyan, orange, violet in turn")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  cmd.add_option("-o,--output", a->output,
                 "Output video (.mkv/.avi/.mp4/pattern.png) or image (.png/.jpg); truth "
                 "files are written beside it as OUT.truth.*")
      ->required();
  return [a, &flags] { return RunRender(*a, flags); };
}

}  // namespace tumbler::app
