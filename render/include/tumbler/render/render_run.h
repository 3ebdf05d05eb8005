#pragma once
// `tumbler render`'s work: a run's snapshots through the renderers (render.h), each picture with
// its ground truth beside it, every file written together at the end or (an error) none:
//   wall:    OUT video (.mkv FFV1 lossless, .avi MJPG, .mp4 H.264, or frames_%04d.png),
//            OUT.truth.csv (frame, visible, x, y px, z m, phi rad of each tracer), OUT.truth.json,
//            OUT.wallcam.json (the camera, for `tumbler track --wall-camera`);
//   top:     OUT image per frame (PNG/JPEG; several frames: OUT holds a printf pattern, filled with
//            the rotation number with `rotations`, else the frame index), OUT.truth.json (band
//            centre in m and px, rim);
//   section: OUT image, OUT.labels.png (0 outside, 1 gelatin, 2 dark, 3 light), OUT.truth.json;
//   end:     OUT image per frame (as top), OUT.truth.json (the free-surface angle the simulation's
//            observer fits on the snapshot, rad).
// The options are the command's own (docs/formats.md, `tumbler render --help`); errors name them.
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace tumbler::render {

struct RenderRunOptions {
  std::string run;                         // RUN.h5 with snapshots
  std::string view;                        // "wall" | "top" | "section" | "end"
  std::string frames;                      // "A:B" snapshot indices (0-based, B exclusive), "A:", "A"; "" = default
  std::vector<double> rotations;           // rotation counts of the snapshots to render (instead of frames)
  std::string camera;                      // wall: WALLCAM.json; top: CALIB.json intrinsics; "" = default camera
  int width = 640, height = 480;           // px (ignored with a camera)
  double plane_x = 0.0;                    // section: x of the cut plane, m
  double noise = 0.0;                      // sensor noise sigma, 8-bit grey levels
  double blur = 0.0;                       // Gaussian blur sigma, px
  double vignetting = 0.0;                 // brightness loss at the corners, fraction in [0, 1)
  bool shading = false;                    // beads as shaded spheres
  std::string refraction = "on";           // wall: "on" | "off"
  double diameter = 0.0;                   // sphere inner diameter, m (0: /meta tumbler.diameter)
  double thickness = 0.003;                // shell thickness, m
  double shell_index = 1.49;               // shell refractive index of the default wall camera
  double camera_height = 0.0;              // top: camera above the axis, m (0: 20 x the outer radius)
  double fps = 0.0;                        // wall: frame rate (0: from the snapshot times)
  double visible_depth = 0.75;             // wall: beads within this many diameters of the wall are seen
  unsigned seed = 1;                       // noise seed
  std::vector<std::string> tracer_colors;  // "R,G,B" (0..255) per tracer, in tracer order
  std::string output;                      // OUT (see above)

  std::function<void(const std::string& line)> progress;                         // long work (may be empty)
  std::function<void(const std::string& file, std::int64_t snapshot)> on_image;  // each still made
};

// Refuses bad options and outputs that cannot be written, before anything is read (InputError).
void CheckRenderRunOptions(const RenderRunOptions& options);

// Renders and writes everything; returns the summary (`tumbler render --json`): view, run,
// frames, effects, the view's own keys (wall: output, codec, fps, tracers, truth files; stills:
// images), warnings, seconds and ms_per_frame. Throws InputError on bad input.
nlohmann::json RenderRun(const RenderRunOptions& options);

}  // namespace tumbler::render
