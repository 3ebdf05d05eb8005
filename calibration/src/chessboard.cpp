#include "tumbler/calibration/chessboard.h"

#include <algorithm>
#include <cmath>
#include <fstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "tumbler/calibration/image_file.h"
#include "tumbler/core/atomic_file.h"
#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Detected {
  size_t view;                       // index into views
  std::vector<cv::Point2f> corners;  // (cols*rows)
};

}  // namespace

bool ChessboardOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (pattern_cols < 2 || pattern_rows < 2) return fail("pattern: expected at least 2x2 inner corners");
  if (pattern_cols == pattern_rows) return fail("pattern: a square pattern is ambiguous in orientation; use e.g. 9x6");
  if (!(square_size > 0) || !std::isfinite(square_size)) return fail("square: expected a size > 0 (m)");
  if (!(outlier_factor == 0 || outlier_factor > 1) || !std::isfinite(outlier_factor))
    return fail("outlier factor: expected 0 (off) or a number > 1");
  if (min_views < 1) return fail("min views: expected >= 1");
  if (subpix_window < 2) return fail("subpix window: expected >= 2 px");
  return true;
}

std::string ChessboardCalibration::ToJson() const {
  nlohmann::json j;
  const Intrinsics& k = intrinsics;
  j["image_size"] = {k.width, k.height};
  j["camera_matrix"] = {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}};
  j["distortion"] = k.distortion;
  j["rms"] = rms;
  j["views_used"] = views_used;
  j["pattern"] = {options.pattern_cols, options.pattern_rows};
  j["square_size"] = options.square_size;
  j["fix_aspect_ratio"] = options.fix_aspect_ratio;
  j["outlier_factor"] = options.outlier_factor;
  nlohmann::json vs = nlohmann::json::array();
  for (const auto& v : views) {
    nlohmann::json e;
    e["file"] = v.file;
    e["found"] = v.found;
    e["used"] = v.used;
    e["error_px"] = v.found ? nlohmann::json(v.error_px) : nlohmann::json(nullptr);
    e["reason"] = v.reason;
    vs.push_back(e);
  }
  j["views"] = vs;
  return j.dump(2) + "\n";
}

std::string ChessboardCalibration::BriefReport() const {
  const Intrinsics& k = intrinsics;
  return fmt::format(
      "calibrate chessboard: {}/{} views used, rms {:.3f} px, fx {:.2f} fy {:.2f} "
      "cx {:.2f} cy {:.2f} px, k1 {:.4f} k2 {:.4f}",
      views_used, views.size(), rms, k.fx, k.fy, k.cx, k.cy, k.distortion[0], k.distortion[1]);
}

namespace {

// Finds the board in every image (sub-pixel corners), one view each in out->views; all images
// must have one size (*size).
std::vector<Detected> DetectBoards(const std::vector<std::filesystem::path>& images, const ChessboardOptions& options,
                                   const cv::Size& pattern, ChessboardCalibration* out, cv::Size* size) {
  std::string size_from;
  std::vector<Detected> detected;
  for (size_t i = 0; i < images.size(); ++i) {
    ChessboardView v;
    v.file = images[i].string();
    Raster grey_raster = ReadImage(images[i], ImageMode::kGrey);  // InputError naming the file
    const cv::Mat grey(grey_raster.height, grey_raster.width, CV_8UC1, grey_raster.data.data());
    if (size->width == 0) {
      *size = grey.size();
      size_from = v.file;
    } else if (grey.size() != *size) {
      throw InputError(
          fmt::format("{}: image is {}x{} px but {} is {}x{}; all views must come from "
                      "the same camera setting",
                      v.file, grey.cols, grey.rows, size_from, size->width, size->height));
    }
    std::vector<cv::Point2f> corners;
    const bool found =
        cv::findChessboardCorners(grey, pattern, corners, cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE);
    if (found) {
      cv::cornerSubPix(grey, corners, cv::Size(options.subpix_window, options.subpix_window), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 30, 1e-4));
      v.found = true;
      detected.push_back({i, std::move(corners)});
    } else {
      v.reason = fmt::format("no {}x{} board found", pattern.width, pattern.height);
    }
    out->views.push_back(std::move(v));
  }
  return detected;
}

}  // namespace

ChessboardCalibration CalibrateChessboard(const std::vector<std::filesystem::path>& images,
                                          const ChessboardOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("calibrate chessboard: " + why);
  if (images.empty()) throw InputError("calibrate chessboard: no images given");
  const cv::Size pattern(options.pattern_cols, options.pattern_rows);
  std::vector<cv::Point3f> board;
  for (int r = 0; r < pattern.height; ++r)
    for (int c = 0; c < pattern.width; ++c)
      board.emplace_back(float(c * options.square_size), float(r * options.square_size), 0.f);

  ChessboardCalibration out;
  out.options = options;
  cv::Size size;
  const std::vector<Detected> detected = DetectBoards(images, options, pattern, &out, &size);

  int flags = 0;
  if (options.fix_aspect_ratio) flags |= cv::CALIB_FIX_ASPECT_RATIO;
  if (options.zero_tangential) flags |= cv::CALIB_ZERO_TANGENT_DIST;
  std::vector<char> use(detected.size(), 1);
  cv::Mat K, D;
  for (int round = 0;; ++round) {
    std::vector<std::vector<cv::Point3f>> obj;
    std::vector<std::vector<cv::Point2f>> img;
    std::vector<size_t> idx;
    for (size_t d = 0; d < detected.size(); ++d)
      if (use[d]) {
        obj.push_back(board);
        img.push_back(detected[d].corners);
        idx.push_back(d);
      }
    if (static_cast<int>(idx.size()) < options.min_views) {
      int found = static_cast<int>(detected.size());
      throw InputError(fmt::format(
          "calibrate chessboard: only {} usable view(s) of {} image(s) ({} with a {}x{} board found, "
          "{} dropped as outliers); need at least {}",
          idx.size(), images.size(), found, pattern.width, pattern.height, found - int(idx.size()), options.min_views));
    }
    K = cv::Mat::eye(3, 3, CV_64F);
    D = cv::Mat::zeros(5, 1, CV_64F);
    std::vector<cv::Mat> rvecs, tvecs;
    out.rms = cv::calibrateCamera(obj, img, size, K, D, rvecs, tvecs, flags);
    std::vector<double> errors(idx.size());
    for (size_t v = 0; v < idx.size(); ++v) {
      std::vector<cv::Point2f> proj;
      cv::projectPoints(board, rvecs[v], tvecs[v], K, D, proj);
      double ss = 0;
      for (size_t c = 0; c < proj.size(); ++c) {
        const cv::Point2f e = proj[c] - img[v][c];
        ss += double(e.x) * e.x + double(e.y) * e.y;
      }
      errors[v] = std::sqrt(ss / proj.size());
      out.views[detected[idx[v]].view].error_px = errors[v];
    }
    if (options.outlier_factor == 0) break;
    const double med = Median(errors);
    bool dropped = false;
    for (size_t v = 0; v < idx.size(); ++v)
      if (errors[v] > options.outlier_factor * med) {
        use[idx[v]] = 0;
        dropped = true;
        out.views[detected[idx[v]].view].reason = fmt::format(
            "outlier: reprojection error {:.3f} px > {:g} x median {:.3f} px", errors[v], options.outlier_factor, med);
      }
    if (!dropped) break;
  }
  out.views_used = 0;
  for (size_t d = 0; d < detected.size(); ++d) {
    out.views[detected[d].view].used = use[d] != 0;
    out.views_used += use[d] != 0;
  }
  Intrinsics& k = out.intrinsics;
  k.width = size.width;
  k.height = size.height;
  k.fx = K.at<double>(0, 0);
  k.fy = K.at<double>(1, 1);
  k.cx = K.at<double>(0, 2);
  k.cy = K.at<double>(1, 2);
  for (int i = 0; i < 5; ++i) k.distortion[i] = D.at<double>(i);
  return out;
}

void WriteCalibration(const ChessboardCalibration& calibration, const std::filesystem::path& file) {
  WriteFileAtomically(file, calibration.ToJson());
}

}  // namespace tumbler::calibration
