// `tumbler repose IMG... [--rises right|left] [--interval S] [--diameter D --fill F --rpm R
// --particle-diameter d] [-o REPOSE.h5] [--json]`: the dynamic angle of repose from photos along
// the rotation axis (imaging/repose.h), per image and as the mean over the images, in degrees;
// -o writes them as the experiment's free_surface table, which `compare` and `fit-material` read
// like the simulation's.
#include "tumbler/imaging/repose.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"
#include "tumbler/core/outputs.h"

namespace tumbler::app {
namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

struct ReposeArgs {
  std::vector<std::string> images;
  std::string output;
  std::string rises = "right";
  std::string calib;
  double chord_fraction = 0.6;
  double interval = 1.0;
  std::string shape = "sphere";
  double diameter = 0.0, fill = 0.0, rpm = 0.0, particle_diameter = 0.0;
};

imaging::ReposeSource SourceOf(const ReposeArgs& a, const GlobalFlags& flags) {
  imaging::ReposeSource src;
  src.author = flags.author;
  src.images = a.images;
  for (std::size_t i = 0; i < a.images.size(); ++i) src.times.push_back(i * a.interval);
  if (a.diameter > 0) {
    if (a.shape != "sphere" && a.shape != "cylinder")
      throw InputError(fmt::format("--shape: expected sphere or cylinder with --diameter, got '{}'", a.shape));
    TumblerGeometry t;
    t.shape = a.shape == "sphere" ? TumblerShape::kSphere : TumblerShape::kCylinder;
    t.diameter = a.diameter;
    if (t.shape == TumblerShape::kCylinder) t.width = a.diameter;
    src.geometry = t;
    src.fill = a.fill;
    src.rpm = a.rpm;
    src.particle_diameter = a.particle_diameter;
  }
  return src;
}

int RunRepose(const ReposeArgs& a, const GlobalFlags& flags) {
  imaging::ReposeOptions o;
  o.chord_fraction = a.chord_fraction;
  if (a.rises != "right" && a.rises != "left")
    throw InputError(fmt::format("--rises: expected right or left (the side the bed rises toward), got '{}'", a.rises));
  o.rises = a.rises == "right" ? imaging::RisingSide::kRight : imaging::RisingSide::kLeft;
  if (!a.calib.empty()) o.intrinsics = calibration::LoadIntrinsics(a.calib);
  std::string why;
  if (!o.IsValid(&why)) throw InputError("repose: --" + why);
  if (!(a.interval > 0)) throw InputError("--interval: expected a time between photos > 0 s");
  for (const std::string& f : a.images) CheckInputFile(f, "an image file (PNG, JPEG, ...)");
  if (!a.output.empty()) {
    OutputSet outs{.inputs = {a.images.begin(), a.images.end()}, .files = {a.output}};
    outs.inputs.push_back(a.calib);
    CheckOutputs(outs);
  }
  imaging::ReposeSource source = SourceOf(a, flags);
  source.options = o;

  std::vector<imaging::ReposeMeasurement> ms;
  nlohmann::json images = nlohmann::json::array();
  double sum = 0, sum2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < a.images.size(); ++i) {
    const calibration::Raster image = calibration::ReadRaster(a.images[i]);
    if (i == 0) source.image_width = image.width, source.image_height = image.height;
    const imaging::ReposeMeasurement m = imaging::MeasureRepose(image, o);
    ms.push_back(m);
    images.push_back({{"file", a.images[i]},
                      {"ok", m.ok},
                      {"angle_deg", JsonNumber(m.angle * kDeg)},
                      {"angle_se_deg", JsonNumber(m.angle_se * kDeg)},
                      {"columns", m.columns},
                      {"rms_px", JsonNumber(m.rms_px)},
                      {"note", m.note}});
    if (m.ok) {
      sum += m.angle * kDeg, sum2 += m.angle * kDeg * m.angle * kDeg, ++n;
    } else {
      std::fprintf(stderr, "tumbler repose: %s: %s\n", a.images[i].c_str(), m.note.c_str());
    }
    PrintProgress(flags, fmt::format("repose: {} ({}/{})", a.images[i], i + 1, a.images.size()));
  }
  if (n == 0)
    throw InputError(fmt::format("{}: no image gave a free-surface angle ({})", a.images.front(), ms.front().note));
  const double mean = sum / n;
  const double sd = n > 1 ? std::sqrt(std::max(0.0, (sum2 - n * mean * mean) / (n - 1))) : NAN;
  if (!a.output.empty()) imaging::WriteReposeStore(a.output, ms, source);
  nlohmann::json j = {{"images", images},
                      {"measured", n},
                      {"mean_deg", mean},
                      {"sd_deg", JsonNumber(sd)},
                      {"se_deg", JsonNumber(sd / std::sqrt(n))},
                      {"output", a.output}};
  if (flags.json) {
    PrintJson(j);
    return 0;
  }
  for (const auto& e : images)
    if (e["ok"].get<bool>())
      std::printf("%s: %.2f +- %.2f deg (%d columns)\n", e["file"].get<std::string>().c_str(),
                  e["angle_deg"].get<double>(), e["angle_se_deg"].get<double>(), e["columns"].get<int>());
  std::printf("dynamic angle of repose: %.2f deg (sd %.2f over %d images)%s%s\n", mean, sd, n,
              a.output.empty() ? "" : " -> ", a.output.c_str());
  return 0;
}

}  // namespace

Action AttachRepose(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<ReposeArgs>();
  cmd.add_option("IMAGES", a->images,
                 "Photos along the rotation axis: the bed dark against a bright (backlit) background "
                 "(`tumbler render --view end` makes them)")
      ->required();
  cmd.add_option("-o,--output", a->output, "REPOSE.h5: the experiment's free_surface table (time s, angle rad, ok)");
  cmd.add_option("--rises", a->rises, "The image side the bed rises toward (the side the tumbler's bottom moves to)")
      ->capture_default_str();
  cmd.add_option("--calib", a->calib,
                 "CALIB.json (`tumbler calibrate chessboard`): undistort each photo first (pixels; lens distortion "
                 "bends a straight surface)");
  cmd.add_option("--chord-fraction", a->chord_fraction,
                 "Central fraction of the bed's width whose upper edge is fitted (away from the wall)")
      ->capture_default_str();
  cmd.add_option("--interval", a->interval, "Time between the photos, s (the table's time column)")
      ->capture_default_str();
  cmd.add_option("--shape", a->shape, "Tumbler shape for /meta: sphere or cylinder")->capture_default_str();
  cmd.add_option("--diameter", a->diameter, "Tumbler inner diameter, m (with --fill etc.: /meta tumbler keys)");
  cmd.add_option("--fill", a->fill, "Fill fraction f of the tumbler, (0, 1)");
  cmd.add_option("--rpm", a->rpm, "Rotation speed, rev/min");
  cmd.add_option("--particle-diameter", a->particle_diameter, "Bead diameter d, m");
  return [a, &flags] { return RunRepose(*a, flags); };
}

}  // namespace tumbler::app
