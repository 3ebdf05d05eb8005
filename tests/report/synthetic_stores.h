#pragma once
// Synthetic observation files for the compare/report tests, written through the core store API
// (the same schema `tumbler track` and the simulation observers write).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "tumbler/core/observations.h"
#include "tumbler/core/store.h"

namespace tumbler::testing {

// /meta of a spherical tumbler (extra keys read by report::TumblerFromMeta).
inline FileMeta SphereMeta(FileKind kind, double diameter, double fill, double d, double rpm) {
  FileMeta m;
  m.kind = kind;
  m.source = kind == FileKind::kSimulation ? "# synthetic scene\n[tumbler]\nshape = \"sphere\"\n"
                                           : "{\"synthetic\": \"calibration\"}";
  m.source_name = kind == FileKind::kSimulation ? "synthetic.toml" : "calib.json";
  m.effects =
      kind == FileKind::kSimulation ? std::vector<std::string>{"friction", "smooth_wall"} : std::vector<std::string>{};
  m.extra["tumbler.shape"] = "sphere";
  m.extra["tumbler.diameter"] = std::to_string(diameter);
  m.extra["tumbler.fill"] = std::to_string(fill);
  m.extra["particles.diameter"] = std::to_string(d);
  m.extra["tumbler.rpm"] = std::to_string(rpm);
  return m;
}

inline ObservationTable PassesTable(const std::vector<double>& z, const std::vector<double>& dz) {
  ObservationTable t;
  t.name = tables::kPasses;
  t.AddReal("z", "m", z);
  t.AddReal("dz", "m", dz);
  std::vector<std::int64_t> n(z.size(), 1), id(z.size());
  for (std::size_t i = 0; i < id.size(); ++i) id[i] = static_cast<std::int64_t>(i);
  t.AddInteger("n_passes", "1", n);
  t.AddReal("t_first", "s", std::vector<double>(z.size(), 0.0));
  t.AddReal("t_second", "s", std::vector<double>(z.size(), 1.0));
  t.AddInteger("id", "1", id);
  return t;
}

inline ObservationTable BandTable(const std::vector<double>& rotations, const std::vector<double>& center,
                                  const std::vector<double>& err) {
  ObservationTable t;
  t.name = tables::kBand;
  t.AddReal("rotations", "1", rotations);
  t.AddReal("center", "m", center);
  t.AddReal("sigma", "m", std::vector<double>(center.size(), 0.01));
  t.AddReal("center_err", "m", err);
  return t;
}

inline ObservationTable ResidenceTable(const std::vector<double>& tau, const std::vector<double>& tau_fl) {
  ObservationTable t;
  t.name = tables::kResidence;
  t.AddReal("tau_over_T", "1", tau);
  t.AddReal("tau_fl_over_T", "1", tau_fl);
  return t;
}

// The free surface of a simulation (observer free_surface): time (s), angle (rad), ok.
inline ObservationTable FreeSurfaceTable(const std::vector<double>& time, const std::vector<double>& angle) {
  ObservationTable t;
  t.name = "free_surface";
  t.AddReal("time", "s", time);
  t.AddReal("angle", "rad", angle);
  t.AddInteger("ok", "1", std::vector<std::int64_t>(time.size(), 1));
  return t;
}

// Band edges vs depth in two yz planes, the band bent poleward at the top (like Fig. 2).
inline ObservationTable SectionTable(double shift, const std::string& image) {
  ObservationTable t;
  t.name = tables::kSectionBand;
  std::vector<double> px, depth, left, right;
  for (double x : {0.0, 0.01}) {
    for (int k = 0; k <= 8; ++k) {
      const double y = 0.005 * k;  // m below the surface
      const double bend = shift * std::exp(-y / 0.01) - 0.3 * shift * std::exp(-(y - 0.02) * (y - 0.02) / 1e-4);
      px.push_back(x);
      depth.push_back(y);
      left.push_back(-0.043 - bend);
      right.push_back(-0.018 - bend);
    }
  }
  t.AddReal("plane_x", "m", px);
  t.AddReal("depth", "m", depth);
  t.AddReal("left", "m", left);
  t.AddReal("right", "m", right);
  if (!image.empty()) t.attributes["image"] = image;
  return t;
}

inline void WriteStore(const std::filesystem::path& path, const FileMeta& meta,
                       const std::vector<ObservationTable>& tables_to_write) {
  StoreWriterOptions o;
  o.write_xdmf = false;
  StoreWriter w(path, o);
  w.WriteMeta(meta);
  for (const auto& t : tables_to_write) w.WriteTable(t);
  w.Commit();
}

// A drift curve like the paper's Fig. 9a: dz/d = 3 x - 2.778 x^3 (max ~1.2 at z/w ~ 0.6) plus
// Gaussian scatter of width `noise` (in d); positions uniform in [-x_max, x_max] (z/w).
inline void DriftSample(std::size_t n, double x_max, double scale, double noise, double w, double d, unsigned seed,
                        std::vector<double>* z, std::vector<double>* dz) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(-x_max, x_max);
  std::normal_distribution<double> nz(0.0, noise);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = ux(rng);
    const double y = scale * (3.0 * x - 2.778 * x * x * x) + nz(rng);
    z->push_back(x * w);
    dz->push_back(y * d);
  }
}

// The full pair used by the CLI and browser tests: sphere D = 14 cm, f = 50 % (w = R = 7 cm),
// d = 2 mm; experiment |z/w| < 0.5, simulation everywhere with 10 % more drift.
inline void WritePaperLikePair(const std::filesystem::path& exp, const std::filesystem::path& sim,
                               const std::string& exp_image = "", const std::string& sim_image = "") {
  const double D = 0.14, fill = 0.5, d = 0.002, w = 0.07;
  std::vector<double> ze, dze, zs, dzs;
  DriftSample(900, 0.5, 1.0, 3.0, w, d, 7, &ze, &dze);
  DriftSample(20000, 0.98, 1.1, 3.0, w, d, 11, &zs, &dzs);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> te(0.535, 0.009), tfe(0.066, 0.007), ts(0.537, 0.006), tfs(0.066, 0.007);
  std::vector<double> tau_e, tau_fl_e, tau_s, tau_fl_s;
  for (int i = 0; i < 20; ++i) {
    tau_e.push_back(te(rng));
    tau_fl_e.push_back(tfe(rng));
  }
  for (int i = 0; i < 16; ++i) {
    tau_s.push_back(ts(rng));
    tau_fl_s.push_back(tfs(rng));
  }
  WriteStore(exp, SphereMeta(FileKind::kExperiment, D, fill, d, 10.0),
             {PassesTable(ze, dze),
              BandTable({0, 4, 10, 25}, {-0.0305, -0.0386, -0.0300, -0.0235}, {0.001, 0.0012, 0.0015, 0.002}),
              SectionTable(0.006, exp_image), ResidenceTable(tau_e, tau_fl_e)});
  WriteStore(sim, SphereMeta(FileKind::kSimulation, D, fill, d, 10.0),
             {PassesTable(zs, dzs),
              BandTable({0, 4, 10, 25}, {-0.0305, -0.0401, -0.0310, -0.0228}, {0.0008, 0.001, 0.0011, 0.0012}),
              SectionTable(0.009, sim_image), ResidenceTable(tau_s, tau_fl_s)});
}

}  // namespace tumbler::testing
