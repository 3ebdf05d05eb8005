// WALLCAM.json reading and writing (format in wall_camera.h).
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/error.h"
#include "tumbler/core/input_file.h"

namespace tumbler::calibration {

namespace {
using nlohmann::json;

Intrinsics IntrinsicsFromJson(const json& j, const std::string& where) {
  Intrinsics k;
  const auto& size = j.at("image_size");
  k.width = size.at(0).get<int>();
  k.height = size.at(1).get<int>();
  const auto& m = j.at("camera_matrix");
  k.fx = m.at(0).at(0).get<double>();
  k.cx = m.at(0).at(2).get<double>();
  k.fy = m.at(1).at(1).get<double>();
  k.cy = m.at(1).at(2).get<double>();
  if (j.contains("distortion")) {
    const auto& d = j.at("distortion");
    for (size_t i = 0; i < 5 && i < d.size(); ++i) k.distortion[i] = d.at(i).get<double>();
  }
  std::string why;
  if (!k.IsValid(&why)) throw InputError(where + ": intrinsics: " + why);
  return k;
}
}  // namespace

WallCamera LoadWallCamera(const std::string& file) {
  CheckInputFile(file, "a wall-camera file (JSON)");
  std::ifstream in(file);
  if (!in) throw InputError(file + ": cannot open wall-camera file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw InputError(file + ": not valid JSON (byte " + std::to_string(e.byte) +
                     "): expected a wall-camera file {intrinsics, cam_from_tumbler, shell}");
  }
  std::string key = "intrinsics";
  try {
    Intrinsics k;
    if (j.contains("intrinsics")) {
      k = IntrinsicsFromJson(j.at("intrinsics"), file);
    } else if (j.contains("calibration")) {
      key = "calibration";
      std::filesystem::path p = j.at("calibration").get<std::string>();
      if (p.is_relative()) p = std::filesystem::path(file).parent_path() / p;
      k = LoadIntrinsics(p);
    } else {
      throw InputError(file + ": missing key 'intrinsics' (or 'calibration': path)");
    }
    key = "cam_from_tumbler";
    const json& pj = j.at("cam_from_tumbler");
    Pose pose;
    Eigen::Vector3d t;
    for (int i = 0; i < 3; ++i) t[i] = pj.at("translation").at(i).get<double>();
    if (pj.contains("rotation")) {
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) pose.rotation(r, c) = pj.at("rotation").at(r).at(c).get<double>();
      pose.translation = t;
    } else {
      Eigen::Vector3d aa;
      for (int i = 0; i < 3; ++i) aa[i] = pj.at("angle_axis").at(i).get<double>();
      pose = Pose::FromAngleAxis(aa, t);
    }
    key = "shell";
    Shell shell;
    const json& sj = j.at("shell");
    shell.inner_radius = sj.at("inner_radius").get<double>();
    shell.thickness = sj.value("thickness", shell.thickness);
    shell.refractive_index = sj.value("refractive_index", shell.refractive_index);
    shell.outside_index = sj.value("outside_index", shell.outside_index);
    shell.medium_index = sj.value("medium_index", shell.medium_index);
    shell.min_cos_incidence = sj.value("min_cos_incidence", shell.min_cos_incidence);
    WallCamera cam(k, pose, shell);
    std::string why;
    if (!cam.IsValid(&why)) throw InputError(file + ": " + why);
    return cam;
  } catch (const json::exception& e) {
    throw InputError(file + ": key '" + key + "': " + e.what());
  }
}

std::string WallCameraToJson(const WallCamera& cam) {
  const Intrinsics& k = cam.intrinsics();
  json j;
  j["intrinsics"] = {{"image_size", {k.width, k.height}},
                     {"camera_matrix", {{k.fx, 0.0, k.cx}, {0.0, k.fy, k.cy}, {0.0, 0.0, 1.0}}},
                     {"distortion", k.distortion}};
  const Pose& p = cam.cam_from_tumbler();
  json rot = json::array();
  for (int r = 0; r < 3; ++r) rot.push_back({p.rotation(r, 0), p.rotation(r, 1), p.rotation(r, 2)});
  j["cam_from_tumbler"] = {{"rotation", rot},
                           {"translation", {p.translation.x(), p.translation.y(), p.translation.z()}}};
  const Shell& s = cam.shell();
  j["shell"] = {{"inner_radius", s.inner_radius},         {"thickness", s.thickness},
                {"refractive_index", s.refractive_index}, {"outside_index", s.outside_index},
                {"medium_index", s.medium_index},         {"min_cos_incidence", s.min_cos_incidence}};
  return j.dump(2);
}

}  // namespace tumbler::calibration
