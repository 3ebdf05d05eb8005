// `tumbler band IMG... [--axis x|y] [--calib CALIB.json] [--roi x,y,w,h] [-o BAND.h5] [--json]`
// The band of light beads on the free surface: Gaussian centre per image and, for many
// images, centre vs rotations as observations (imaging/band.h).
#include "tumbler/imaging/band.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/calibration/intrinsics.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/core/error.h"
#include "tumbler/core/image_header.h"
#include "tumbler/core/input_file.h"
#include "tumbler/core/outputs.h"

namespace tumbler::app {
namespace {

struct BandArgs {
  std::vector<std::string> images;
  std::string axis = "x";
  std::string calib;
  std::string roi;
  std::string output;
  std::vector<double> rotations;
  double diameter = 0.14;
  int peaks = 1;
  std::string baseline = "constant";
  double streamwise_fraction = 0.8;
  int bin = 1;
};

// The band options from the command line (axis, scale, fit, ROI).
imaging::BandOptions BandOptionsOf(const BandArgs& a) {
  imaging::BandOptions o;
  if (a.axis == "x")
    o.axis = calibration::ImageAxis::kX;
  else if (a.axis == "y")
    o.axis = calibration::ImageAxis::kY;
  else
    throw InputError(fmt::format("--axis: expected x or y (image direction of the rotation axis), got '{}'", a.axis));
  o.top_view.axis = o.axis;
  o.top_view.diameter = a.diameter;
  o.fit.num_peaks = a.peaks;
  if (!core::ParseBaseline(a.baseline, &o.fit.baseline))
    throw InputError(fmt::format("--baseline: expected none, constant, linear or exponential, got '{}'", a.baseline));
  o.streamwise_fraction = a.streamwise_fraction;
  o.bin_px = a.bin;
  if (!a.roi.empty()) {
    char extra = 0;
    if (std::sscanf(a.roi.c_str(), "%d,%d,%d,%d%c", &o.roi_x, &o.roi_y, &o.roi_width, &o.roi_height, &extra) != 4 ||
        o.roi_width <= 0 || o.roi_height <= 0 || o.roi_x < 0 || o.roi_y < 0)
      throw InputError(fmt::format("--roi: expected x,y,w,h in pixels (w, h > 0), got '{}'", a.roi));
  }
  std::string why;
  if (!o.IsValid(&why)) throw InputError("band: " + why);
  return o;
}

// One image's entry of the --json output.
nlohmann::json BandImageJson(const std::string& f, const imaging::BandResult& r, double rot) {
  nlohmann::json e;
  e["file"] = f;
  e["ok"] = r.peak.ok;
  e["center_px"] = JsonNumber(r.peak.center);
  e["sigma_px"] = JsonNumber(r.peak.sigma);
  e["center_err_px"] = JsonNumber(r.peak.center_err);
  e["sigma_err_px"] = JsonNumber(r.peak.sigma_err);
  e["amplitude"] = JsonNumber(r.peak.amplitude);
  if (r.has_scale) {
    e["center_m"] = JsonNumber(r.center_m);
    e["sigma_m"] = JsonNumber(r.sigma_m);
    e["center_err_m"] = JsonNumber(r.center_err_m);
    e["sigma_err_m"] = JsonNumber(r.sigma_err_m);
    e["metres_per_px"] = r.metres_per_px;
  }
  if (r.rim_found) e["rim"] = {{"cx", r.rim.cx}, {"cy", r.rim.cy}, {"r", r.rim.r}};
  e["rotations"] = JsonNumber(rot);
  e["glare_pixels"] = r.glare_pixels;
  e["message"] = r.peak.message;
  return e;
}

// The experiment file holds the images with a fitted band; the others are named on stderr (and
// in the JSON with ok = false). With none fitted, nothing is written.
void WriteFittedBands(const BandArgs& a, const GlobalFlags& flags, const std::vector<imaging::BandResult>& results,
                      const std::vector<double>& rotations) {
  std::vector<imaging::BandResult> fitted;
  std::vector<double> fitted_rotations;
  for (size_t i = 0; i < results.size(); ++i) {
    if (!std::isfinite(rotations[i]))
      throw InputError(a.images[i] + ": no rotation number in the file name; give --rotations");
    if (!results[i].peak.ok) {
      if (!flags.quiet)
        std::fprintf(stderr, "band: %s: no band fitted, left out of %s (%s)\n", a.images[i].c_str(), a.output.c_str(),
                     results[i].peak.message.c_str());
      continue;
    }
    fitted.push_back(results[i]);
    fitted_rotations.push_back(rotations[i]);
  }
  if (fitted.empty())
    throw InputError(a.images.front() + ": no band fitted in any image (" + results.front().peak.message +
                     "); not writing " + a.output);
  imaging::BandSource source;
  source.calib_name = a.calib;
  if (!a.calib.empty()) {
    std::ifstream in(a.calib);
    source.calib_text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  source.author = flags.author;
  source.diameter = a.diameter;
  imaging::WriteBandStore(a.output, fitted_rotations, fitted, source);
  if (!flags.json) std::printf("wrote %s (table band, %zu rows)\n", a.output.c_str(), fitted.size());
}

int RunBand(const BandArgs& a, const GlobalFlags& flags) {
  {
    OutputSet outs;
    outs.inputs.assign(a.images.begin(), a.images.end());
    outs.inputs.push_back(a.calib);
    outs.files = {a.output};
    CheckOutputs(outs);
  }
  const imaging::BandOptions o = BandOptionsOf(a);
  std::optional<calibration::Intrinsics> k;
  if (!a.calib.empty()) k = calibration::LoadIntrinsics(a.calib);
  if (!a.rotations.empty() && a.rotations.size() != a.images.size())
    throw InputError(fmt::format("--rotations: {} values for {} images", a.rotations.size(), a.images.size()));
  for (const std::string& f : a.images) {  // every image exists and is of a size we read, before any work
    CheckInputFile(f, "an image file (PNG, JPEG, ...)");
    CheckImagePixels(f);
  }

  std::vector<imaging::BandResult> results;
  std::vector<double> rotations;
  nlohmann::json imgs = nlohmann::json::array();
  for (size_t i = 0; i < a.images.size(); ++i) {
    const std::string& f = a.images[i];
    PrintProgress(flags, fmt::format("band: {} ({}/{})", f, i + 1, a.images.size()));
    const calibration::Raster img = calibration::ReadRaster(f);
    imaging::BandResult r = imaging::MeasureBand(img, o, k ? &*k : nullptr, f);
    double rot = NAN;
    if (!a.rotations.empty())
      rot = a.rotations[i];
    else
      imaging::RotationsFromFileName(f, &rot);
    imgs.push_back(BandImageJson(f, r, rot));
    if (!flags.json) std::printf("%s: %s\n", f.c_str(), r.BriefReport().c_str());
    results.push_back(std::move(r));
    rotations.push_back(rot);
  }
  if (!a.output.empty()) WriteFittedBands(a, flags, results, rotations);
  if (flags.json) {
    nlohmann::json j;
    j["images"] = imgs;
    j["axis"] = a.axis;
    j["diameter_m"] = a.diameter;
    if (!a.output.empty()) j["output"] = a.output;
    PrintJson(j);
  }
  return 0;
}

}  // namespace

Action AttachBand(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<BandArgs>();
  cmd.add_option("images", a->images, "Top-view photos of the free surface (PNG/JPEG/...)")->required();
  cmd.add_option("--axis", a->axis, "Image direction of the rotation axis: x or y")->capture_default_str();
  cmd.add_option("--calib", a->calib, "Camera calibration (JSON from `tumbler calibrate`): undistort first");
  cmd.add_option("--roi", a->roi, "Free-surface region x,y,w,h (px); default: found inside the rim");
  cmd.add_option("--diameter", a->diameter, "Tumbler (rim) diameter for the metre scale (m)")->capture_default_str();
  cmd.add_option("--rotations", a->rotations, "Rotations of each image (1), instead of from the file names")
      ->delimiter(',');
  cmd.add_option("--peaks", a->peaks, "Gaussian peaks in the profile fit (count)")->capture_default_str();
  cmd.add_option("--baseline", a->baseline, "Profile baseline: none, constant, linear or exponential")
      ->capture_default_str();
  cmd.add_option("--streamwise-fraction", a->streamwise_fraction,
                 "Central fraction of the surface's streamwise extent averaged (1)")
      ->capture_default_str();
  cmd.add_option("--bin", a->bin, "Image columns per profile point (px)")->capture_default_str();
  cmd.add_option("-o,--output", a->output, "Write centre vs rotations as observations (HDF5, table band)");
  return [a, &flags] { return RunBand(*a, flags); };
}

}  // namespace tumbler::app
