// `tumbler calibrate chessboard IMG... --pattern 9x6 --square S -o CALIB.json [--json]`
// Camera intrinsics from chessboard photos (calibration/chessboard.h).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "output.h"
#include "tumbler/calibration/chessboard.h"
#include "tumbler/core/error.h"
#include "tumbler/core/outputs.h"

namespace tumbler::app {
namespace {

struct ChessboardArgs {
  std::vector<std::string> images;
  std::string pattern = "9x6";
  double square = 0.025;
  std::string output;
  double outlier_factor = 3.0;
  int min_views = 3;
  bool fix_aspect = false;
  bool zero_tangential = false;
};

void ParsePattern(const std::string& s, calibration::ChessboardOptions* o) {
  int c = 0, r = 0;
  char x = 0, extra = 0;
  if (std::sscanf(s.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3 || (x != 'x' && x != 'X'))
    throw InputError(fmt::format("--pattern: expected COLSxROWS inner corners (e.g. 9x6), got '{}'", s));
  o->pattern_cols = c;
  o->pattern_rows = r;
}

int RunChessboard(const ChessboardArgs& a, const GlobalFlags& flags) {
  {
    OutputSet outs;
    outs.inputs.assign(a.images.begin(), a.images.end());
    outs.files = {a.output};
    CheckOutputs(outs);
  }
  calibration::ChessboardOptions o;
  ParsePattern(a.pattern, &o);
  o.square_size = a.square;
  o.outlier_factor = a.outlier_factor;
  o.min_views = a.min_views;
  o.fix_aspect_ratio = a.fix_aspect;
  o.zero_tangential = a.zero_tangential;
  std::string why;
  if (!o.IsValid(&why)) throw InputError("calibrate chessboard: --" + why);
  std::vector<std::filesystem::path> files(a.images.begin(), a.images.end());
  PrintProgress(flags, fmt::format("calibrate: detecting a {}x{} board in {} image(s)", o.pattern_cols, o.pattern_rows,
                                   files.size()));
  const calibration::ChessboardCalibration c = calibration::CalibrateChessboard(files, o);
  calibration::WriteCalibration(c, a.output);
  if (flags.json) {
    nlohmann::json j = nlohmann::json::parse(c.ToJson());
    j["output"] = a.output;
    PrintJson(j);
  } else {
    std::printf("%s\n", c.BriefReport().c_str());
    for (const auto& v : c.views)
      if (!v.used) std::printf("  dropped %s: %s\n", v.file.c_str(), v.reason.c_str());
    std::printf("wrote %s\n", a.output.c_str());
  }
  return 0;
}

}  // namespace

Action AttachCalibrate(CLI::App& cmd, const GlobalFlags& flags) {
  cmd.require_subcommand(1);
  auto a = std::make_shared<ChessboardArgs>();
  CLI::App* cb = cmd.add_subcommand("chessboard", "Intrinsics from chessboard photos (OpenCV), outlier views dropped");
  cb->fallthrough();
  cb->add_option("images", a->images, "Chessboard photos (PNG/JPEG/...), one camera setting")->required();
  cb->add_option("--pattern", a->pattern, "Inner corners COLSxROWS (count, e.g. 9x6)")->capture_default_str();
  cb->add_option("--square", a->square, "Side of one chessboard square (m)")->capture_default_str();
  cb->add_option("-o,--output", a->output, "Calibration file to write (JSON)")->required();
  cb->add_option("--outlier-factor", a->outlier_factor,
                 "Drop views whose reprojection error exceeds this x the median (1; 0 = keep all)")
      ->capture_default_str();
  cb->add_option("--min-views", a->min_views, "Fewest usable views accepted (count)")->capture_default_str();
  cb->add_flag("--fix-aspect-ratio", a->fix_aspect, "Solve with fx = fy (as OpenCV's sample with -a 1)");
  cb->add_flag("--zero-tangential", a->zero_tangential, "Solve with p1 = p2 = 0");
  return [a, &flags] { return RunChessboard(*a, flags); };
}

}  // namespace tumbler::app
