// The experiment's methods on a simulated run whose truth is known (the run itself): the
// snapshots rendered through the wall cameras (render/: WallRenderer, VideoOutput, what
// `tumbler render --view wall` runs), the videos tracked (imaging/: TrackVideo, ComputePasses,
// ResidenceFromSightingsOf, what `tumbler track` runs), the results against the run.
//
// Scene (one run, computed once per build through shared_run.h): scenes.h
// kHalfFillTracerScene, D = 3 cm, f = 50 %, d = 2 mm and a 3 mm tracer started at the wall,
// 30 rpm, 3 rotations, snapshots every 0.02 s (the cameras' 50 frames/s: at 30 rpm the wall moves
// 0.9 mm, ~8 px of the 160 x 120 default wall camera, per frame).
// Passes before 0.5 T (the spin-up) are not used.
//
// ClosedLoop.PassCountsFromTheWallVideoMatchTheRun: the tracer and the 59 beads with the most
// passes at the wall in the run's own passes table are rendered in turn as "the tracer" through
// the default camera below the tumbler (160 x 120 px; a bead ~9 px across); the passes are counted from the
// cycle fitted to all their sighting intervals together (imaging/passes.h
// FitCycleToSightings). Truth: the bead's unwrapped azimuth about the bed's centroid in its
// slice (the beads within 2 d of its z) advances 2 pi per cycle whatever the wall does, so
// n_true = round(delta azimuth / 2 pi) between the two sightings. Asserted: n right for >= 95 %
// of the pairs within 6 passes; the mean dz per pass from the video within its 95 % interval of
// the mean truth dz over the same pairs (z of the bead's centre projected radially on the wall,
// what the camera sees, at the sightings' middle frames, divided by n_true); and the fitted
// cycle within 0.03 T of the run's over the same pairs (their summed intervals over their summed
// azimuth turns / 2 pi: the true mean cycle, no rounding). The check can fail: the same pairs
// counted from the geometric stay alone (the count before this cycle fit) miss the 95 %.
//
// TableII.TracerMethodVideoMatchesTheSimulation: the 3 mm tracer (started at z = 0.6 R) and, per
// side, the beads with the most wall passes at 0.45 R < |z| < 0.8 R (ten per side), rendered
// through a camera on the rotation axis beyond the pole of their side (it sees the whole latitude
// circle of the wall there, a stay from its start to its end; nearer the equator it would see
// the wall at a grazing angle through the shell, nearer the pole the slice is so narrow that a
// bead never leaves the wall),
// their sightings give tau (seen at the wall), tau_fl (away from it) and the cycle (imaging
// residence.h); the run's residence observer with its default method "wall" gives the same for
// the same beads. Both as residence tables into report::Compare (what `tumbler compare` runs):
// tau/T, tau_fl/T and the cycle agree within the comparison's 95 % criterion. The check can
// fail: the run's observer with the old "solid-body" method (stays end where the bead leaves
// solid-body rotation, below the surface) differs from the video by more than that criterion.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <fmt/format.h>
#include <gtest/gtest.h>

#include "slow/scenes.h"
#include "slow/shared_run.h"
#include "tumbler/calibration/wall_camera.h"
#include "tumbler/core/cycle.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/imaging/passes.h"
#include "tumbler/imaging/residence.h"
#include "tumbler/imaging/tracker.h"
#include "tumbler/imaging/video_source.h"
#include "tumbler/render/render.h"
#include "tumbler/render/video.h"
#include "tumbler/report/compare.h"
#include "tumbler/sim/observer.h"

namespace tumbler {
namespace {

namespace fs = std::filesystem;
constexpr double kD = 0.03, kRi = 0.015, kd = 0.002, kRpm = 30.0, kT = 2.0, kFps = 50.0;
constexpr std::size_t kPassBeads = 60, kResidenceBeads = 10;  // rendered as tracers (the tracer among them)
constexpr double kPi = std::numbers::pi;

// The run's frames in memory (positions, species, diameters), once per process.
struct SimRun {
  fs::path file;
  std::vector<Frame> frames;
  std::vector<double> times;
  int tracer = -1;
  std::vector<int> beads;  // the beads rendered as tracers (the tracer first)
  // For the pole cameras: per side (0: z > 0, 1: z < 0) the beads with the most wall passes at
  // 0.45 R < |z| < 0.8 R on that side (where a pole camera sees the wall at < 65 degrees from its
  // normal, and a slice is wide enough for a bead to leave the wall), the tracer first if it is one.
  std::vector<int> side_beads[2];
};

const SimRun& TheRun() {
  static const SimRun r = [] {
    SimRun out;
    out.file = testing::GetSharedRun(testing::kHalfFillTracerName, testing::kHalfFillTracerScene).file;
    const StoreReader rd(out.file);
    out.times = rd.times();
    for (std::size_t i = 0; i < rd.frame_count(); ++i) {
      Frame f = rd.ReadFrame(i);
      f.velocity.clear();
      f.angular_velocity.clear();
      out.frames.push_back(std::move(f));
    }
    out.tracer = static_cast<int>(rd.meta().extra.at("tracer_id").Integer().value_or(-1));
    // The beads with the most wall passes after the spin-up (the run's own passes table).
    const ObservationTable p = rd.ReadTable("passes");
    std::map<std::int64_t, int> count, side_count[2];
    for (std::size_t i = 0; i < p.rows(); ++i) {
      if (p.Real("t_first")[i] < 0.5 * kT) continue;
      const std::int64_t id = p.Integer("id")[i];
      const double zr = p.Real("z")[i] / kRi;
      if (std::abs(zr) > 0.45 && std::abs(zr) < 0.8) ++side_count[zr > 0 ? 0 : 1][id];
      if (id != out.tracer) ++count[id];
    }
    for (int side = 0; side < 2; ++side) {
      std::vector<std::pair<int, std::int64_t>> by;
      for (auto [id, n] : side_count[side]) by.push_back({id == out.tracer ? -1000000 : -n, id});
      std::sort(by.begin(), by.end());
      for (std::size_t k = 0; k < by.size() && out.side_beads[side].size() < kResidenceBeads; ++k)
        out.side_beads[side].push_back(static_cast<int>(by[k].second));
    }
    std::vector<std::pair<int, std::int64_t>> by;
    for (auto [id, n] : count) by.push_back({-n, id});
    std::sort(by.begin(), by.end());
    out.beads.push_back(out.tracer);
    for (std::size_t k = 0; k < by.size() && out.beads.size() < kPassBeads; ++k)
      out.beads.push_back(static_cast<int>(by[k].second));
    std::printf("run: %zu frames %.3f..%.3f s; tracer %d; beads rendered:", out.frames.size(), out.times.front(),
                out.times.back(), out.tracer);
    for (int b : out.beads) std::printf(" %d", b);
    std::printf("\n");
    return out;
  }();
  return r;
}

const std::array<double, 3> kTracerRgb{215, 55, 45};  // render::Palette::tracer (BGR 45, 55, 215)

// Renders bead `bead` as the tracer through `camera` into `video` and tracks it back.
imaging::TrackResult RenderAndTrack(const SimRun& run, int bead, const calibration::WallCamera& camera,
                                    const fs::path& video, double* render_s, double* track_s) {
  render::WallViewOptions wo;
  wo.camera = camera;
  const render::WallRenderer renderer(wo);
  auto t0 = std::chrono::steady_clock::now();
  {
    render::VideoOutput out(video.string(), kFps, camera.intrinsics().width, camera.intrinsics().height);
    for (std::size_t k = 0; k < run.frames.size(); ++k) {
      Frame f = run.frames[k];  // a copy: species changed for this bead
      for (auto& s : f.species)
        if (s == 2) s = 0;
      f.species[bead] = 2;
      out.Write(renderer.Render(f, static_cast<std::int64_t>(k)));
    }
    out.Commit();
  }
  auto t1 = std::chrono::steady_clock::now();
  imaging::TrackRunOptions to;
  to.tracker.tracer_colors = {kTracerRgb};
  to.tracker.localize.half_window = 0;
  to.wall_camera = renderer.camera();
  imaging::VideoSource src(video.string());
  imaging::TrackResult r = imaging::TrackVideo(src, to);
  auto t2 = std::chrono::steady_clock::now();
  *render_s += std::chrono::duration<double>(t1 - t0).count();
  *track_s += std::chrono::duration<double>(t2 - t1).count();
  fs::remove(video);
  return r;
}

imaging::ComputePassesOptions Passes(int bead) {
  imaging::ComputePassesOptions o;
  o.rpm = kRpm;
  o.diameter = kD;
  o.fill = 0.5;
  o.tracer_id = bead;
  return o;
}

// The bead's unwrapped azimuth about its slice's bed centroid, and its centre projected on the wall.
struct Truth {
  std::vector<double> azimuth, z_wall;
};
Truth TruthOf(const SimRun& run, int bead) {
  Truth t;
  double prev = 0, turns = 0;
  for (std::size_t k = 0; k < run.frames.size(); ++k) {
    const std::vector<double>& p = run.frames[k].position;
    const double x = p[3 * bead], y = p[3 * bead + 1], z = p[3 * bead + 2];
    double cx = 0, cy = 0;
    int n = 0;
    for (std::size_t i = 0; i < p.size() / 3; ++i)
      if (std::abs(p[3 * i + 2] - z) < 2 * kd) cx += p[3 * i], cy += p[3 * i + 1], ++n;
    cx /= n;
    cy /= n;
    const double a = std::atan2(y - cy, x - cx);
    if (k > 0) {
      double da = a - prev;
      while (da > kPi) da -= 2 * kPi;
      while (da < -kPi) da += 2 * kPi;
      turns += da;
    } else {
      turns = a;
    }
    prev = a;
    t.azimuth.push_back(turns);
    t.z_wall.push_back(kRi * z / std::sqrt(x * x + y * y + z * z));
  }
  return t;
}

std::size_t FrameOf(double t_mid) { return static_cast<std::size_t>(std::lround(t_mid * kFps)); }

TEST(ClosedLoop, PassCountsFromTheWallVideoMatchTheRun) {
  const SimRun& run = TheRun();
  ASSERT_NEAR(run.times[1] - run.times[0], 1.0 / kFps, 1e-9);
  ASSERT_NEAR(run.times[0], 0.0, 1e-9);
  const calibration::WallCamera cam = render::DefaultWallCamera(kRi, 0.003, 160, 120);
  double render_s = 0, track_s = 0;
  std::vector<std::vector<imaging::Sighting>> sightings;
  for (int b : run.beads) {
    const imaging::TrackResult r = RenderAndTrack(
        run, b, cam, fs::path(TUMBLER_TEST_TMP) / fmt::format("closed_loop_{}.mkv", b), &render_s, &track_s);
    std::vector<imaging::Sighting> s;
    for (const imaging::Sighting& si : r.sightings)
      if (si.t_mid >= 0.5 * kT) s.push_back(si);
    sightings.push_back(std::move(s));
  }
  std::vector<const std::vector<imaging::Sighting>*> all;
  for (const auto& s : sightings) all.push_back(&s);
  const core::CycleFit fit = imaging::FitCycleToSightings(all, Passes(0));
  ASSERT_TRUE(fit.ok) << fit.note;

  int pairs = 0, right = 0, right_geometry = 0;
  double cycle_time = 0, cycle_turns = 0;
  std::vector<double> dz_video, dz_truth;
  for (std::size_t k = 0; k < run.beads.size(); ++k) {
    const int b = run.beads[k];
    imaging::ComputePassesOptions po = Passes(b);
    po.cycle = imaging::CycleSource::kGiven;
    po.cycle_offset = fit.offset;
    const imaging::PassesSummary p = imaging::ComputePasses(sightings[k], po);
    po.cycle = imaging::CycleSource::kGeometry;  // the old count, tau_geom alone: must be worse
    const imaging::PassesSummary pg = imaging::ComputePasses(sightings[k], po);
    const Truth truth = TruthOf(run, b);
    // every consecutive pair of mapped sightings within 6 true passes
    std::vector<const imaging::Sighting*> m;
    for (const auto& s : sightings[k])
      if (s.wall_ok) m.push_back(&s);
    for (std::size_t i = 1; i < m.size(); ++i) {
      const std::size_t f1 = FrameOf(m[i - 1]->t_mid), f2 = FrameOf(m[i]->t_mid);
      const long n_true = std::lround((truth.azimuth[f2] - truth.azimuth[f1]) / (2 * kPi));
      if (n_true < 1 || n_true > 6) continue;
      ++pairs;
      cycle_time += m[i]->t_mid - m[i - 1]->t_mid;
      cycle_turns += (truth.azimuth[f2] - truth.azimuth[f1]) / (2 * kPi);
      for (const imaging::Pass& ps : pg.passes)
        if (ps.t_first == m[i - 1]->t_mid && ps.n_passes == n_true) ++right_geometry;
      const imaging::Pass* found = nullptr;
      for (const imaging::Pass& ps : p.passes)
        if (ps.t_first == m[i - 1]->t_mid) found = &ps;
      if (found && found->n_passes == n_true) {
        ++right;
        dz_video.push_back(found->dz);
        dz_truth.push_back((truth.z_wall[f2] - truth.z_wall[f1]) / n_true);
      } else {
        std::printf("bead %d: pair at %.2f s: n_true %ld, counted %d (%.2f cycles)\n", b, m[i - 1]->t_mid, n_true,
                    found ? found->n_passes : 0, (m[i]->t_mid - m[i - 1]->t_mid) / (0.5 * kT + fit.offset));
      }
    }
  }
  const double cycle_true = cycle_time / cycle_turns;
  const double cycle_fit = 0.5 * kT + fit.offset;
  auto mean_se = [](const std::vector<double>& v, double* se) {
    double m = 0;
    for (double x : v) m += x / v.size();
    double ss = 0;
    for (double x : v) ss += (x - m) * (x - m);
    *se = std::sqrt(ss / (v.size() - 1) / v.size());
    return m;
  };
  double se_v = 0, se_t = 0;
  const double mv = mean_se(dz_video, &se_v), mt = mean_se(dz_truth, &se_t);
  std::printf("closed loop: %zu beads; rendering %.0f s, tracking %.0f s (measured under load)\n", run.beads.size(),
              render_s, track_s);
  std::printf("cycle: fitted %.3f T (%d intervals, %.0f %% within 0.25 of an integer); run %.3f T\n", cycle_fit / kT,
              fit.pairs, 100 * fit.fraction, cycle_true / kT);
  std::printf("pairs within 6 true passes: %d, n right %d (%.1f %%); counted from tau_geom alone: %d right (%.1f %%)\n",
              pairs, right, 100.0 * right / pairs, right_geometry, 100.0 * right_geometry / pairs);
  std::printf("dz per pass over the right pairs: video %+.3f +- %.3f d, truth %+.3f +- %.3f d (n %zu)\n", mv / kd,
              1.96 * se_v / kd, mt / kd, 1.96 * se_t / kd, dz_video.size());
  ASSERT_GE(pairs, 30);
  EXPECT_GE(right, 0.95 * pairs);
  // The check can fail: the same criterion rejects the count from the geometric stay alone (a
  // cycle of T/2 against ~0.7 T: n = 1 pairs longer than 0.75 T and every n >= 2 pair come out
  // one too many; 54 of 62 right when this was written).
  EXPECT_LT(right_geometry, 0.95 * pairs);
  EXPECT_NEAR(mv, mt, 1.96 * se_v);
  EXPECT_NEAR(cycle_fit / kT, cycle_true / kT, 0.03);
}

// A camera on the rotation axis beyond the pole on the side `sign` (+1: z > 0), looking at the
// tumbler's centre, image y down (along -y), 160 x 160 px; the sphere fills ~90 % of the image.
calibration::WallCamera PoleCamera(double sign) {
  calibration::Intrinsics k;
  k.width = k.height = 160;
  const double L = 10 * kD, ro = kRi + 0.003;
  k.fx = k.fy = 0.45 * 160 / std::tan(std::asin(ro / L));
  k.cx = k.cy = 79.5;
  calibration::Pose pose;
  // camera axes in tumbler coordinates: x_cam = sign * x, y_cam = -y, z_cam = -sign * z
  pose.rotation << sign, 0, 0, 0, -1, 0, 0, 0, -sign;
  pose.translation = -pose.rotation * Eigen::Vector3d(0, 0, sign * L);
  calibration::Shell shell;
  shell.inner_radius = kRi;
  shell.thickness = 0.003;
  return calibration::WallCamera(k, pose, shell);
}

// The residence observer (`method`) on `beads` of the run: one table, each bead's cycles under
// its id.
ObservationTable ObservedResidence(const StoreReader& rd, const TumblerKeys& keys, const std::vector<int>& beads,
                                   sim::ResidenceMethod method) {
  std::vector<std::unique_ptr<sim::Observer>> obs;
  sim::ResidenceOptions ro;
  ro.method = method;
  obs.push_back(sim::MakeResidenceObserver(sim::ObserverContext::FromKeys(keys, 0.0, beads), ro));
  sim::ObserveRunOptions oo;
  oo.skip_before = 0.5 * kT - 0.005;
  const sim::ObserveRunSummary s = sim::ObserveStore(rd, obs, oo);
  return s.outputs.at(0).tables.at(0);
}

// A file of `kind` holding one table and the run's tumbler keys.
void WriteTableFile(const fs::path& file, FileKind kind, const TumblerKeys& keys, const ObservationTable& t) {
  StoreWriterOptions so;
  so.write_xdmf = false;
  StoreWriter w(file, so);
  FileMeta meta;
  meta.kind = kind;
  meta.source_name = "closed_loop_test";
  WriteTumblerKeys(keys, &meta);
  w.WriteMeta(meta);
  w.WriteTable(t);
  w.Commit();
}

// The residence rows of a comparison, as Table II prints them.
void PrintResidence(const report::Comparison& x, const char* video_label) {
  const auto& e = *x.experiment.residence;
  const auto& s = *x.simulation.residence;
  std::printf("| %s | tau/T %.3f +- %.3f (%zu) | tau_fl/T %.3f +- %.3f | cycle %.3f +- %.3f |\n", video_label,
              e.tau_mean, e.tau_sd, e.passes, e.tau_fl_mean, e.tau_fl_sd, e.cycle_mean, e.cycle_sd);
  std::printf("| simulation (%s) | tau/T %.3f +- %.3f (%zu) | tau_fl/T %.3f +- %.3f | cycle %.3f +- %.3f |\n",
              s.method.c_str(), s.tau_mean, s.tau_sd, s.passes, s.tau_fl_mean, s.tau_fl_sd, s.cycle_mean, s.cycle_sd);
  std::printf("  differences: tau %+.4f +- %.4f, tau_fl %+.4f +- %.4f, cycle %+.4f +- %.4f\n",
              x.residence->tau_difference, x.residence->tau_combined_se, x.residence->tau_fl_difference,
              x.residence->tau_fl_combined_se, x.residence->cycle_difference, x.residence->cycle_combined_se);
}

TEST(TableII, TracerMethodVideoMatchesTheSimulation) {
  const SimRun& run = TheRun();
  std::vector<int> beads;
  for (const auto& list : run.side_beads) beads.insert(beads.end(), list.begin(), list.end());
  // Experiment side: each pole camera, the beads of its side.
  double render_s = 0, track_s = 0;
  std::vector<std::vector<imaging::Sighting>> sightings;
  std::vector<imaging::TrackResult> tracks;
  std::vector<int> bead_of;
  for (double side : {+1.0, -1.0}) {
    const calibration::WallCamera cam = PoleCamera(side);
    for (int b : run.side_beads[side > 0 ? 0 : 1]) {
      tracks.push_back(RenderAndTrack(run, b, cam, fs::path(TUMBLER_TEST_TMP) / fmt::format("table2_{}.mkv", b),
                                      &render_s, &track_s));
      {
        int mapped = 0;
        for (const auto& si : tracks.back().sightings) mapped += si.wall_ok;
        std::printf("pole camera %+.0f, bead %d: %zu detections, %zu sightings (%d on the wall)\n", side, b,
                    tracks.back().detections.size(), tracks.back().sightings.size(), mapped);
      }
      bead_of.push_back(b);
    }
  }
  // The cycle that decides "the next sighting is the next cycle": fitted to all intervals.
  std::vector<std::vector<imaging::Sighting>> kept;
  for (const auto& t : tracks) {
    std::vector<imaging::Sighting> s;
    for (const auto& si : t.sightings)
      if (si.t_mid >= 0.5 * kT) s.push_back(si);
    kept.push_back(std::move(s));
  }
  std::vector<const std::vector<imaging::Sighting>*> all;
  for (const auto& s : kept) all.push_back(&s);
  const core::CycleFit fit = imaging::FitCycleToSightings(all, Passes(0));
  ASSERT_TRUE(fit.ok) << fit.note;
  imaging::ResidenceFromSightings pooled;
  std::size_t cam_index = 0;
  for (double side : {+1.0, -1.0}) {
    const calibration::WallCamera cam = PoleCamera(side);
    for (std::size_t k = 0; k < run.side_beads[side > 0 ? 0 : 1].size(); ++k, ++cam_index) {
      imaging::ComputePassesOptions po = Passes(bead_of[cam_index]);
      po.cycle = imaging::CycleSource::kGiven;
      po.cycle_offset = fit.offset;
      const imaging::PassesSummary p = imaging::ComputePasses(kept[cam_index], po);
      imaging::ResidenceFromSightingsOptions ro;
      ro.fps = kFps;
      ro.omega = 2 * kPi / kT;
      ro.tracer_id = bead_of[cam_index];
      const imaging::ResidenceFromSightings r = imaging::ResidenceFromSightingsOf(kept[cam_index], p, cam, kD, ro);
      pooled.rows.insert(pooled.rows.end(), r.rows.begin(), r.rows.end());
      pooled.sightings += r.sightings;
      pooled.complete += r.complete;
      pooled.next_cycle += r.next_cycle;
    }
  }
  std::printf(
      "table II video: %zu bead-camera videos; rendering %.0f s, tracking %.0f s (measured under load); "
      "%d sightings, %d complete, %zu cycles\n",
      tracks.size(), render_s, track_s, pooled.sightings, pooled.complete, pooled.rows.size());

  // Simulation side: the residence observer on the same beads, both methods.
  const StoreReader rd(run.file);
  const TumblerKeys keys = *ReadTumblerKeys(rd.meta());
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / "table2";
  fs::create_directories(dir);
  WriteTableFile(dir / "video.h5", FileKind::kExperiment, keys, imaging::ResidenceTable(pooled));
  WriteTableFile(dir / "wall.h5", FileKind::kSimulation, keys,
                 ObservedResidence(rd, keys, beads, sim::ResidenceMethod::kWall));
  WriteTableFile(dir / "solid.h5", FileKind::kSimulation, keys,
                 ObservedResidence(rd, keys, beads, sim::ResidenceMethod::kSolidBody));
  const report::Comparison c = report::Compare(dir / "video.h5", dir / "wall.h5");
  const report::Comparison old = report::Compare(dir / "video.h5", dir / "solid.h5");
  ASSERT_TRUE(c.residence && old.residence);
  PrintResidence(c, "video (tracer seen at the wall)");
  PrintResidence(old, "video");
  std::printf("paper Table II (D = 14 cm, simulation, 30 rpm): tau/T 0.586 +- 0.009, tau_fl/T 0.129 +- 0.006\n");
  ASSERT_GE(c.experiment.residence->passes, 10u);
  EXPECT_TRUE(c.residence->same_method);
  EXPECT_TRUE(c.residence->tau_agree);
  EXPECT_TRUE(c.residence->tau_fl_agree);
  EXPECT_TRUE(c.residence->cycle_agree);
  // The old cut (solid-body rotation, no wall) is not what the camera sees.
  EXPECT_FALSE(old.residence->tau_agree && old.residence->tau_fl_agree);
}

}  // namespace
}  // namespace tumbler
