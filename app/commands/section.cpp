// `tumbler section IMG [-o LABELS.png] [--observations OBS.h5] [--json]`
// Segment a gelatin cross-section photo (imaging/section.h).
#include "tumbler/imaging/section.h"

#include <cstdio>
#include <memory>
#include <string>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/calibration/raster.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"

namespace tumbler::app {
namespace {

struct SectionArgs {
  std::string image;
  std::string labels;
  std::string observations;
  double diameter = 0.14;
  double plane_x = 0.0;
  std::string method = "two-stage";
  int row_step = 0;
};

int RunSection(const SectionArgs& a, const GlobalFlags& flags) {
  CheckOutputs({{a.image}, {a.labels, a.observations}});
  imaging::SectionOptions o;
  o.diameter = a.diameter;
  o.plane_x = a.plane_x;
  o.row_step_px = a.row_step;
  if (a.method == "two-stage")
    o.method = imaging::SectionMethod::kTwoStage;
  else if (a.method == "kmeans3")
    o.method = imaging::SectionMethod::kKmeans3;
  else
    throw InputError(fmt::format("--method: expected two-stage or kmeans3, got '{}'", a.method));
  std::string why;
  if (!o.IsValid(&why)) throw InputError("section: --" + why);
  const calibration::Raster img = calibration::ReadRaster(a.image);
  const imaging::SectionResult r = imaging::SegmentSection(img, o, a.image);
  // Both outputs or neither: the labels wait under their temporary name until the observations
  // are written.
  OutputBatch labels;
  if (!a.labels.empty()) labels.Add(a.labels, calibration::EncodePng(r.labels, a.labels));
  if (!a.observations.empty())
    imaging::WriteSectionStore(a.observations, r, a.plane_x, a.image, a.diameter, flags.author);
  labels.Commit();
  if (flags.json) {
    nlohmann::json j;
    j["file"] = a.image;
    j["circle"] = {{"cx", r.circle.cx}, {"cy", r.circle.cy}, {"r", r.circle.r}};
    j["fractions"] = {{"light", r.fraction_light}, {"dark", r.fraction_dark}, {"gelatin", r.fraction_gelatin}};
    j["surface_found"] = r.surface_found;
    if (r.surface_found) j["surface_y"] = r.surface_y;
    j["metres_per_px"] = r.metres_per_px;
    nlohmann::json band = nlohmann::json::array();
    for (const auto& b : r.band)
      band.push_back({{"y", b.y},
                      {"left", b.left},
                      {"right", b.right},
                      {"level", b.level},
                      {"left_at_wall", b.left_at_wall},
                      {"right_at_wall", b.right_at_wall}});
    j["band"] = band;
    if (!a.labels.empty()) j["labels"] = a.labels;
    if (!a.observations.empty()) j["observations"] = a.observations;
    PrintJson(j);
  } else {
    std::printf("%s\n", r.BriefReport().c_str());
    if (!a.labels.empty()) std::printf("wrote %s (0 outside, 1 gelatin, 2 dark, 3 light)\n", a.labels.c_str());
    if (!a.observations.empty()) std::printf("wrote %s (table section_band)\n", a.observations.c_str());
  }
  return 0;
}

}  // namespace

Action AttachSection(CLI::App& cmd, const GlobalFlags& flags) {
  auto a = std::make_shared<SectionArgs>();
  cmd.add_option("image", a->image, "Cross-section photo (PNG/JPEG/...)")->required();
  cmd.add_option("-o,--output", a->labels, "Label image to write (PNG: 0 outside, 1 gelatin, 2 dark, 3 light)");
  cmd.add_option("--observations", a->observations, "Write band edges vs depth (HDF5, table section_band)");
  cmd.add_option("--diameter", a->diameter, "Tumbler diameter of the cut circle, for metres (m)")
      ->capture_default_str();
  cmd.add_option("--plane-x", a->plane_x, "x offset of the cut plane (m), stored with the observations")
      ->capture_default_str();
  cmd.add_option("--method", a->method, "Pixel classification: two-stage or kmeans3")->capture_default_str();
  cmd.add_option("--row-step", a->row_step, "Rows between band samples (px; 0 = about 100 rows)")
      ->capture_default_str();
  return [a, &flags] { return RunSection(*a, flags); };
}

}  // namespace tumbler::app
