// Wall camera: refraction through the acrylic shell, pixel <-> wall (z, phi), pose fit.
// Truth is independent of the code under test: closed-form ray/sphere geometry, Snell's law
// checked on the traced segments, and the impact-parameter criterion for total internal
// reflection (a ray with impact parameter b about the centre: b < n_m Ri reaches the medium,
// n_m Ri < b < Ro is totally reflected at the inner wall, b > Ro misses the tumbler).
#include "tumbler/calibration/wall_camera.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "tumbler/core/error.h"

namespace tumbler::calibration {
namespace {

constexpr double kPi = std::numbers::pi;

Shell PaperShell() {
  Shell s;
  s.inner_radius = 0.07;
  s.thickness = 0.003;
  s.refractive_index = 1.49;
  return s;
}

Intrinsics Camera(bool distorted) {
  Intrinsics k = Intrinsics::Ideal(640, 480, 600.0);
  if (distorted) k.distortion = {-0.12, 0.03, 1e-3, -5e-4, 0.0};
  return k;
}

// Distance of the line {o + s d} from the origin.
double ImpactParameter(const Eigen::Vector3d& o, const Eigen::Vector3d& d) { return (o - o.dot(d) * d).norm(); }

TEST(WallCamera, PrincipalRayHitsTheBottomOfTheSphereUndeflected) {
  const WallCamera cam = WallCamera::BelowSphere(Camera(false), PaperShell(), 0.05);
  const WallHit h = cam.WallFromPixel({319.5, 239.5});
  ASSERT_TRUE(h.ok()) << ToString(h.status);
  EXPECT_NEAR(h.wall.z, 0.0, 1e-15);
  EXPECT_NEAR(h.wall.phi, 0.0, 1e-15);
  EXPECT_NEAR(h.wall.point_in_tumbler.y(), -0.07, 1e-15);
}

TEST(WallCamera, ImageAxesRunAlongZAndPhi) {
  const WallCamera cam = WallCamera::BelowSphere(Camera(false), PaperShell(), 0.05);
  const WallHit right = cam.WallFromPixel({400, 239.5});
  const WallHit down = cam.WallFromPixel({319.5, 300});
  ASSERT_TRUE(right.ok() && down.ok());
  EXPECT_GT(right.wall.z, 0);
  EXPECT_NEAR(right.wall.phi, 0, 1e-15);
  EXPECT_GT(down.wall.phi, 0);
  EXPECT_NEAR(down.wall.z, 0, 1e-15);
}

TEST(WallCamera, ZeroThicknessIndexOneShellIsTheStraightRaySphereIntersection) {
  Shell s = PaperShell();
  s.thickness = 0.0;
  s.refractive_index = 1.0;
  const WallCamera cam = WallCamera::BelowSphere(Camera(true), s, 0.04);
  const Eigen::Vector3d o = cam.cam_from_tumbler().Center();
  for (double u = 0; u < 640; u += 37.3) {
    for (double v = 0; v < 480; v += 41.7) {
      const Eigen::Vector3d d = cam.cam_from_tumbler().rotation.transpose() * cam.intrinsics().Ray({u, v});
      const double b = o.dot(d), c = o.squaredNorm() - s.inner_radius * s.inner_radius;
      const double disc = b * b - c;
      const WallHit h = cam.WallFromPixel({u, v});
      if (disc <= 0) {
        EXPECT_FALSE(h.ok());
        continue;
      }
      ASSERT_TRUE(h.ok()) << u << " " << v << " " << ToString(h.status);
      const Eigen::Vector3d p = o + (-b - std::sqrt(disc)) * d;
      EXPECT_LT((h.wall.point_in_tumbler - p).norm(), 1e-14);
    }
  }
}

TEST(WallCamera, SnellsLawHoldsAtTheOuterSurface) {
  const Shell s = PaperShell();
  const WallCamera cam = WallCamera::BelowSphere(Camera(false), s, 0.03);
  const Eigen::Vector3d o = cam.cam_from_tumbler().Center();
  int checked = 0;
  for (double u = 5; u < 640; u += 63) {
    for (double v = 5; v < 480; v += 59) {
      const WallHit h = cam.WallFromPixel({u, v});
      if (!h.ok()) continue;
      const Eigen::Vector3d d = cam.cam_from_tumbler().rotation.transpose() * cam.intrinsics().Ray({u, v});
      // Outer hit by hand.
      const double ro = s.outer_radius();
      const double b = o.dot(d), disc = b * b - (o.squaredNorm() - ro * ro);
      const Eigen::Vector3d p1 = o + (-b - std::sqrt(disc)) * d;
      const Eigen::Vector3d n = p1 / ro;
      const Eigen::Vector3d d1 = (h.wall.point_in_tumbler - p1).normalized();
      const double sin_in = d.cross(n).norm(), sin_out = d1.cross(n).norm();
      EXPECT_NEAR(s.outside_index * sin_in, s.refractive_index * sin_out, 1e-12);
      // Coplanar: d, n, d1 lie in one plane.
      EXPECT_NEAR(d.cross(n).normalized().dot(d1), 0.0, 1e-12);
      // The inner wall point is on the inner sphere.
      EXPECT_NEAR(h.wall.point_in_tumbler.norm(), s.inner_radius, 1e-15);
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

// Sweep pixels across the silhouette: the status follows the impact parameter exactly.
void ExpectStatusFollowsImpactParameter(const Shell& s) {
  // A wide-angle camera close to the shell sees past the silhouette.
  const WallCamera cam = WallCamera::BelowSphere(Intrinsics::Ideal(2000, 2000, 300.0), s, 0.01);
  const Eigen::Vector3d o = cam.cam_from_tumbler().Center();
  int ok = 0, tir = 0, miss = 0;
  for (double u = 999.5; u < 2000; u += 0.731) {
    const Eigen::Vector2d px(u, 999.5 + 0.3 * (u - 999.5));
    const Eigen::Vector3d d = cam.cam_from_tumbler().rotation.transpose() * cam.intrinsics().Ray(px);
    const double b = ImpactParameter(o, d);
    const WallHit h = cam.WallFromPixel(px);
    if (h.ok()) {
      EXPECT_TRUE(h.wall.point_in_tumbler.allFinite());
      EXPECT_TRUE(std::isfinite(h.wall.z) && std::isfinite(h.wall.phi));
    }
    const double rel = 1e-9;
    if (b < s.medium_index * s.inner_radius * (1 - rel) && b < s.outer_radius() * (1 - 1e-4)) {
      EXPECT_EQ(h.status, WallStatus::kOk) << b;
      ok += h.ok();
    } else if (b > s.outer_radius() * (1 + rel)) {
      EXPECT_EQ(h.status, WallStatus::kMissesShell) << b;
      ++miss;
    } else if (b > s.medium_index * s.inner_radius * (1 + rel) && b < s.outer_radius() * (1 - 1e-4)) {
      EXPECT_EQ(h.status, WallStatus::kTotalInternalReflection) << b;
      ++tir;
    }
  }
  EXPECT_GT(ok, 10);
  EXPECT_GT(miss, 10);
  if (s.medium_index * s.inner_radius < s.outer_radius()) {
    EXPECT_GT(tir, 3);
  }
}

TEST(WallCamera, TotalInternalReflectionAndMissesAreFlagged_AirInside) {
  Shell s = PaperShell();
  s.thickness = 0.01;  // a thick shell widens the TIR ring (Ri < b < Ro)
  ExpectStatusFollowsImpactParameter(s);
}

TEST(WallCamera, WaterInsideRemovesTotalInternalReflection) {
  Shell s = PaperShell();
  s.thickness = 0.01;
  s.medium_index = 1.333;  // n_m Ri = 0.0933 > Ro = 0.08: every ray that enters reaches the wall
  ExpectStatusFollowsImpactParameter(s);
}

TEST(WallCamera, GrazingRaysAreFlaggedNotNaN) {
  Shell s = PaperShell();
  s.min_cos_incidence = 0.2;
  const WallCamera cam = WallCamera::BelowSphere(Intrinsics::Ideal(2000, 2000, 300.0), s, 0.01);
  const Eigen::Vector3d o = cam.cam_from_tumbler().Center();
  int grazing = 0;
  for (double u = 999.5; u < 2000; u += 0.5) {
    const Eigen::Vector2d px(u, 999.5);
    const Eigen::Vector3d d = cam.cam_from_tumbler().rotation.transpose() * cam.intrinsics().Ray(px);
    const double b = ImpactParameter(o, d);
    const double cos_outer = std::sqrt(std::max(0.0, 1 - std::pow(b / s.outer_radius(), 2)));
    const WallHit h = cam.WallFromPixel(px);
    if (b < s.outer_radius() && cos_outer < 0.2 - 1e-9) {
      EXPECT_EQ(h.status, WallStatus::kGrazing) << b;
      ++grazing;
    }
  }
  EXPECT_GT(grazing, 5);
}

void ExpectRoundTrip(const WallCamera& cam, double tol_px) {
  int n = 0;
  double worst = 0;
  for (double u = 0; u <= 639; u += 7.13) {
    for (double v = 0; v <= 479; v += 6.91) {
      const Eigen::Vector2d px(u, v);
      const WallHit h = cam.WallFromPixel(px);
      if (!h.ok()) continue;
      const PixelHit back = cam.PixelFromWall(h.wall);
      ASSERT_TRUE(back.ok()) << u << " " << v << " " << ToString(back.status);
      worst = std::max(worst, (back.pixel - px).norm());
      ++n;
    }
  }
  EXPECT_GT(n, 3000);
  EXPECT_LT(worst, tol_px);
}

TEST(WallCamera, RoundTripPixelWallPixelIdeal) {
  ExpectRoundTrip(WallCamera::BelowSphere(Camera(false), PaperShell(), 0.05), 1e-6);
}

TEST(WallCamera, RoundTripPixelWallPixelDistortedTiltedWaterFilled) {
  Shell s = PaperShell();
  s.medium_index = 1.333;
  s.thickness = 0.005;
  WallCamera cam = WallCamera::BelowSphere(Camera(true), s, 0.03);
  Pose p = cam.cam_from_tumbler();
  p = Pose::FromAngleAxis(p.AngleAxis() + Eigen::Vector3d(0.05, -0.03, 0.02),
                          p.translation + Eigen::Vector3d(0.004, -0.002, 0.003));
  cam.set_cam_from_tumbler(p);
  ExpectRoundTrip(cam, 1e-6);
}

TEST(WallCamera, FarSideOfTheSphereIsNotVisible) {
  const WallCamera cam = WallCamera::BelowSphere(Camera(false), PaperShell(), 0.05);
  EXPECT_EQ(cam.PixelFromWall(0.0, kPi).status, WallStatus::kNotVisible);  // the top
  const PixelHit h = cam.PixelFromWall(0.01, 0.2);
  ASSERT_TRUE(h.ok());
  EXPECT_TRUE(h.pixel.allFinite());
}

TEST(WallCamera, RefractionMovesTheImageOfAWallPoint) {
  // Straight projection vs refracted: for a point off the axis the refracted pixel differs,
  // and a tracer at larger |z| is pulled toward the image centre less than... sanity: differs.
  const WallCamera cam = WallCamera::BelowSphere(Camera(false), PaperShell(), 0.05);
  const WallPoint w = MakeWallPoint(0.07, 0.02, 0.1);
  const Eigen::Vector2d straight = cam.intrinsics().Project(cam.cam_from_tumbler() * w.point_in_tumbler);
  const PixelHit h = cam.PixelFromWall(w);
  ASSERT_TRUE(h.ok());
  EXPECT_GT((h.pixel - straight).norm(), 0.1);
}

TEST(WallCamera, PoseFitRecoversThePoseFromWallMarks) {
  const Shell s = PaperShell();
  WallCamera truth = WallCamera::BelowSphere(Camera(true), s, 0.04);
  const Pose true_pose =
      Pose::FromAngleAxis(truth.cam_from_tumbler().AngleAxis() + Eigen::Vector3d(0.03, 0.02, -0.04),
                          truth.cam_from_tumbler().translation + Eigen::Vector3d(0.002, -0.003, 0.001));
  truth.set_cam_from_tumbler(true_pose);
  std::vector<WallMark> marks;
  for (double z = -0.03; z <= 0.03; z += 0.01) {
    for (double phi = -0.4; phi <= 0.4; phi += 0.2) {
      const PixelHit h = truth.PixelFromWall(z, phi);
      if (!h.ok()) continue;
      marks.push_back({z, phi, h.pixel});
    }
  }
  ASSERT_GE(marks.size(), 20u);
  const Pose start = WallCamera::BelowSphere(Camera(true), s, 0.04).cam_from_tumbler();
  const PoseFitSummary sum = FitPose(truth.intrinsics(), s, marks, start);
  EXPECT_TRUE(sum.converged) << sum.BriefReport();
  EXPECT_LT(sum.rms_px, 1e-6) << sum.BriefReport();
  EXPECT_LT((sum.cam_from_tumbler.rotation - true_pose.rotation).norm(), 1e-8);
  EXPECT_LT((sum.cam_from_tumbler.translation - true_pose.translation).norm(), 1e-9);

  // With 0.2 px noise on the marks the pose still comes back to ~1e-4 and the RMS ~ noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0, 0.2);
  for (auto& m : marks) m.pixel += Eigen::Vector2d(noise(rng), noise(rng));
  const PoseFitSummary noisy = FitPose(truth.intrinsics(), s, marks, start);
  EXPECT_TRUE(noisy.converged);
  EXPECT_LT(noisy.rms_px, 0.35);
  EXPECT_GT(noisy.rms_px, 0.1);
  EXPECT_LT((noisy.cam_from_tumbler.translation - true_pose.translation).norm(), 2e-4);
}

TEST(WallCamera, PoseFitNeedsThreeMarks) {
  EXPECT_THROW(FitPose(Camera(false), PaperShell(), {{0, 0, {1, 1}}}, Pose()), InputError);
}

TEST(WallCamera, JsonRoundTripAndErrors) {
  const WallCamera cam = WallCamera::BelowSphere(Camera(true), PaperShell(), 0.05);
  const std::filesystem::path dir = TUMBLER_TEST_TMP;
  const auto file = dir / "wallcam_rt.json";
  std::ofstream(file) << WallCameraToJson(cam);
  const WallCamera back = LoadWallCamera(file.string());
  const WallHit a = cam.WallFromPixel({100, 200}), b = back.WallFromPixel({100, 200});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_NEAR(a.wall.z, b.wall.z, 1e-15);
  EXPECT_NEAR(a.wall.phi, b.wall.phi, 1e-15);

  const auto bad = dir / "wallcam_bad.json";
  std::ofstream(bad) << R"({"intrinsics": {"image_size": [640, 480],
      "camera_matrix": [[600,0,320],[0,600,240],[0,0,1]]}, "cam_from_tumbler": {"translation": [0,0,0.1]}})";
  try {
    LoadWallCamera(bad.string());
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cam_from_tumbler"), std::string::npos) << e.what();
  }
}

// The image of a bead's face on the wall (the wall points within r of its wall point) against
// an independent integration of its coverage: every sub-pixel of a window traced to the wall
// (WallFromPixel, the forward ray, not the inverse WallDiskImageOffset uses), in the disk or not.
// The data sample's camera (4 cm sphere, 3 mm acrylic, 320 x 240): the offset is ~0 under the
// camera and grows toward the image edge, where the area centroid and the centre's pixel part by
// more than the issue's 0.1 px.
TEST(WallCamera, WallDiskImageOffsetIsTheCentroidOfTheDisksCoverage) {
  Shell s;
  s.inner_radius = 0.02;
  s.thickness = 0.003;
  const WallCamera cam = WallCamera::BelowSphere(Intrinsics::Ideal(320, 240, 1.2 * 320), s, 1.2 * 0.04);
  const double r = 0.001;
  double largest = 0;
  for (const auto& [z, phi] :
       std::vector<std::pair<double, double>>{{0.0, 0.0}, {0.006, 0.2}, {-0.012, -0.4}, {0.011, 0.35}}) {
    const std::optional<Eigen::Vector2d> off = WallDiskImageOffset(cam, z, phi, r);
    ASSERT_TRUE(off.has_value()) << z << " " << phi;
    const PixelHit c = cam.PixelFromWall(z, phi);
    ASSERT_TRUE(c.ok());
    const Eigen::Vector3d q = MakeWallPoint(s.inner_radius, z, phi).point_in_tumbler;
    const int sub = 16;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double n = 0;
    for (int py = static_cast<int>(c.pixel.y()) - 12; py <= static_cast<int>(c.pixel.y()) + 12; ++py)
      for (int px = static_cast<int>(c.pixel.x()) - 12; px <= static_cast<int>(c.pixel.x()) + 12; ++px)
        for (int a = 0; a < sub; ++a)
          for (int b = 0; b < sub; ++b) {
            const Eigen::Vector2d pix(px - 0.5 + (a + 0.5) / sub, py - 0.5 + (b + 0.5) / sub);
            const WallHit h = cam.WallFromPixel(pix);
            if (h.ok() && (h.wall.point_in_tumbler - q).norm() < r) {
              sum += pix;
              n += 1;
            }
          }
    ASSERT_GT(n, 100 * sub * sub);  // a bead of ~14 px across
    const Eigen::Vector2d integrated = sum / n - c.pixel;
    EXPECT_NEAR(off->x(), integrated.x(), 0.01) << "z " << z << " phi " << phi;
    EXPECT_NEAR(off->y(), integrated.y(), 0.01) << "z " << z << " phi " << phi;
    std::printf("z %+.3f phi %+.2f: offset (%+.3f, %+.3f) px, integrated (%+.3f, %+.3f)\n", z, phi, off->x(), off->y(),
                integrated.x(), integrated.y());
    largest = std::max(largest, off->norm());
    if (z == 0.0 && phi == 0.0) {
      EXPECT_LT(off->norm(), 1e-3);
    }
  }
  EXPECT_GT(largest, 0.1);
  // a disk larger than the sphere, or whose rim the camera cannot see: no offset
  EXPECT_FALSE(WallDiskImageOffset(cam, 0.0, 0.0, 0.05).has_value());
  EXPECT_FALSE(WallDiskImageOffset(cam, 0.0, 1.55, r).has_value());
}

}  // namespace
}  // namespace tumbler::calibration
