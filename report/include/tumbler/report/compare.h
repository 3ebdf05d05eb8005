#pragma once
// Experiment vs simulation. Both observation files are read through the core store and analysed
// by the SAME code (core statistics), so a difference in the report is a difference in the data:
//   - axial drift per pass (paper Sec. III B, Fig. 8a): dz/d vs z/w, bins of 1.25 d with means
//     and 95 % confidence intervals, the weighted cubic fit (sampling weights N/n) and its
//     lack-of-fit F-test at the 1 % level;
//   - normalised master curves dz/dz_max vs z/z_max (Fig. 12), z_max and dz_max from the fit;
//   - band centre vs rotations (Fig. 5), band edges vs depth in yz sections (Fig. 2);
//   - residence times tau/T and tau_fl/T (Table II);
// then, bin by bin: difference (simulation - experiment) and its combined standard uncertainty
// sqrt(se_exp^2 + se_sim^2); a bin "agrees" when |difference| <= z * combined, with z the
// two-sided normal quantile of the confidence level (1.96 for 95 %).
//
// Missing data never throws: a side without a table, a table without a column, two files of
// different tumblers, an empty side are recorded in `missing` / `warnings` (messages naming the
// file and the dataset) and the report says so. Only a file that cannot be opened as a tumbler
// store throws InputError (the CLI exits 2).
//
// Where the tumbler comes from: /meta extra keys (all SI strings)
//   tumbler.shape ("sphere" | "double-cone" | "cylinder"), tumbler.diameter,
//   tumbler.equator_diameter, tumbler.pole_diameter, tumbler.width, tumbler.fill,
//   tumbler.rpm, particles.diameter, particles.band_z1, particles.band_z2
// (core/tumbler_keys.h; every tumbler command writes them). A side that gives no geometry
// borrows the other side's, with a warning.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "tumbler/core/cycle.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/store.h"

namespace tumbler::report {

struct CompareOptions {
  double bin_width_d = 1.25;        // drift bin width in particle diameters (paper: 1.25)
  double confidence = 0.95;         // level of the bin confidence intervals, in (0, 1)
  int fit_degree = 3;               // weighted polynomial degree, 1..4 (paper: cubic)
  double lack_of_fit_alpha = 0.01;  // significance level of the lack-of-fit F-test (paper: 1 %)
  std::size_t min_bin_count = 2;    // bins with fewer passes on a side get no CI, not compared
  std::size_t max_points = 20000;   // individual passes drawn per side (all are analysed)
  // Fold the drift about the equator before analysing it (the paper's Fig. 8b shows the right
  // hemisphere): z -> |z|, dz -> sign(z) dz, so both hemispheres' passes fill one curve on
  // 0 <= z/w <= 1 whose poleward drift is positive.
  bool fold = false;
  // Cross-section photos/renders to show (besides those referenced by the files' section_band
  // table attribute "image"); paths as given.
  std::vector<std::filesystem::path> experiment_section_images;
  std::vector<std::filesystem::path> simulation_section_images;
  // The seed-spread null: runs of the simulation's scene with other seeds (one file each),
  // analysed like the simulation; replica - simulation is what chance alone gives.
  std::vector<std::filesystem::path> simulation_replicas;
  // Bootstrap replicas (passes resampled, the fit made again) for the interval of the drift's
  // poleward peak (DriftPeak); 0: the peak without an interval.
  int peak_replicas = 0;
  double repose_skip_rotations = 0.25;  // free-surface frames before this many rotations (the
                                        // spin-up from rest) are left out of the repose angle
  double cycle_skip_rotations = 0.5;    // wall-cycle intervals that begin before this many
                                        // rotations are left out (core/cycle.h WallCycleFromPasses)
  // The cycle offset (in T) the wall-cycle intervals are counted with; absent: each side fits its
  // own. Compare() counts the simulation side (and the replicas) with the experiment's.
  std::optional<double> cycle_count_offset_over_T;

  bool IsValid(std::string* why) const;
};

// What a file says about its tumbler.
struct TumblerInfo {
  bool known = false;                   // shape, size and fill found and valid
  TumblerGeometry tumbler;              // shape and size, m
  double fill = 0.0;                    // fraction of the volume, (0, 1)
  double particle_diameter = 0.0;       // d, m; 0 = not given
  double rpm = 0.0;                     // rotation speed, rev/min; 0 = not given
  double level = 0.0;                   // free-surface level h, m (when known)
  double half_width = 0.0;              // free-surface half width w, m (when known)
  double band_z1 = 0.0, band_z2 = 0.0;  // initial colored band z1 < z < z2, m (both 0: none)
  std::string from;                     // where it was found ("/meta extra", "/meta source [tumbler]",
                                        // "borrowed from <other file>")
  std::string Describe() const;         // e.g. "sphere D = 14 cm, f = 30 %, d = 2 mm, 30 rpm"
};

struct DriftBin {
  double lo = 0.0, hi = 0.0;  // bin edges, z/w
  double center = 0.0;        // (lo + hi)/2, z/w
  std::size_t n = 0;          // passes in the bin
  double mean = 0.0;          // mean dz/d
  double std_error = 0.0;     // standard error of the mean, dz/d (NaN for n < 2)
  double ci_half = 0.0;       // half width of the confidence interval (Student t), dz/d
};

struct DriftFit {
  bool ok = false;  // false: too few distinct bins/passes (see note)
  int degree = 3;
  std::vector<double> coefficients;  // dz/d = sum c_k (z/w)^k, k = 0..degree
  double f_statistic = 0.0;          // lack-of-fit F
  int df_lack_of_fit = 0;            // numerator degrees of freedom (bins - parameters)
  int df_pure_error = 0;             // denominator degrees of freedom (passes - bins)
  double p_value = 0.0;
  bool accepted = false;  // p >= alpha: the polynomial is an adequate fit
  std::string note;       // why not ok, or ""
  double Evaluate(double x) const;
};

struct MasterCurve {
  bool ok = false;
  double z_max_over_w = 0.0;          // position of the fitted maximum on z > 0 (minimum when the
                                      // drift is mostly negative: see note), z/w
  double dz_max_over_d = 0.0;         // fitted maximum, dz/d
  std::vector<double> x, y, ci_half;  // bin means normalised: z/z_max, dz/dz_max (z > 0 bins)
  std::vector<double> fit_x, fit_y;   // the fit normalised the same way
  std::string note;
};

// The paper's Delta z_max: the fitted curve's highest interior maximum on z > 0 (a peak the drift
// rises to and falls from, e.g. Fig. 10's cones at z/w ~ 0.25, Fig. 8a's sphere at ~ 0.6), which
// MasterCurve does not give when the curve's largest excursion is negative (toward the pole).
struct DriftPeak {
  bool found = false;  // the fit has an interior maximum
  double z_over_w = 0.0, dz_over_d = 0.0;
  // Percentile interval (CompareOptions::confidence) of the replicas that have a peak; NaN
  // without replicas. replicas_with_peak / replicas says how sure the peak itself is.
  double z_lo = 0.0, z_hi = 0.0, dz_lo = 0.0, dz_hi = 0.0;
  int replicas = 0, replicas_with_peak = 0;
  std::string note;
};

struct BandPoint {
  double rotations = 0.0;   // 1
  double center = 0.0;      // m
  double sigma = 0.0;       // m
  double center_err = 0.0;  // m (standard error of the fitted centre)
};

struct SectionPlane {
  double plane_x = 0.0;                    // m
  std::vector<double> depth, left, right;  // (rows), m
};

struct ResidenceStats {
  std::size_t passes = 0;
  double tau_mean = 0.0, tau_sd = 0.0;        // tau/T, 1
  double tau_fl_mean = 0.0, tau_fl_sd = 0.0;  // tau_fl/T, 1 (NaN when the column is absent)
  double cycle_mean = 0.0, cycle_sd = 0.0;    // (tau + tau_fl)/T per cycle, 1 (NaN without tau_fl)
  double offset_mean = 0.0, offset_se = 0.0;  // (cycle - tau_geom(z))/T (core/cycle.h), 1; NaN if unknown
  std::string method;  // the table's attribute "method": "wall" (the tracer seen at the wall, both
                       // sides' default), "solid-body" (simulation), "" (not recorded)
};

// How a side's passes were counted (the passes table's attributes, imaging/passes.h); absent
// when the table does not say (the simulation counts passes one by one).
struct PassCycle {
  std::string source;             // "estimate" | "given" | "geometry"
  std::string origin;             // e.g. "fitted to 52 sighting intervals"
  double offset_over_T = 0.0;     // (cycle - tau_geom)/T, 1
  double integer_fraction = 0.0;  // of the pairs within 0.25 of an integer number of cycles
};

// The dynamic angle of repose of a side (table free_surface, column angle, frames with ok = 1
// from options.repose_skip_rotations on).
struct ReposeStats {
  std::size_t frames = 0;
  double mean_deg = 0.0;
  double sd_deg = 0.0;  // over frames (NaN for < 2)
  double se_deg = 0.0;  // sd / sqrt(frames): frames are correlated, see the seed spread
  double from_rotations = 0.0;
  // The surface beads' mean downhill speed (m/s), over the same frames, when the table has a
  // surface_vx column (the simulation's observer; photos give none): frames 0 = not measured.
  std::size_t speed_frames = 0;
  double speed_mean = 0.0, speed_se = 0.0;
};

// One side, analysed.
// The mean trajectory through a run's mean velocity field (`tumbler trajectory`, tables
// `trajectory` and `trajectory_passes`; the paper's Figs. 6 and 9).
struct TrajectoryPath {
  std::vector<double> t, x, y, z;  // s, m
  std::vector<double> pass_t;      // s: each pass through the flowing layer
  std::string start;               // where it started (the table's start_from attribute)
};

struct SideAnalysis {
  std::string role;                          // "experiment" | "simulation" (its place in the report)
  std::filesystem::path path;                // the side's first file
  std::vector<std::filesystem::path> paths;  // all its files (tables of the same name merged)
  FileMeta meta;                             // of the first file that describes the tumbler
  TumblerInfo tumbler;
  std::vector<std::string> tables;    // observation tables present in the file
  std::vector<std::string> missing;   // what the report cannot show for this side, and why
  std::vector<std::string> warnings;  // shown, but worth a look (borrowed geometry, odd units)

  // Axial drift (empty when passes are missing or the geometry is unknown).
  std::vector<double> z_over_w, dz_over_d;  // (passes)
  std::vector<DriftBin> bins;               // every non-empty bin, ascending z
  DriftFit fit;
  MasterCurve master;
  DriftPeak peak;

  std::vector<BandPoint> band;                        // ascending rotations
  std::vector<SectionPlane> sections;                 // ascending plane_x
  std::vector<std::filesystem::path> section_images;  // existing files only
  std::optional<ResidenceStats> residence;
  std::optional<PassCycle> pass_cycle;
  // The cycle at the wall from the passes' single-cycle intervals, measured alike on both sides
  // (core/cycle.h WallCycleFromPasses, from options.cycle_skip_rotations on); absent without a
  // passes table with times, or with too few intervals (then `missing` says so).
  std::optional<core::WallCycle> wall_cycle;
  std::optional<ReposeStats> repose;
  std::optional<TrajectoryPath> trajectory;
  std::string seed;  // /meta seed (simulation runs), "" if none
};

struct BinComparison {
  double lo = 0.0, hi = 0.0, center = 0.0;  // z/w
  std::size_t n_experiment = 0, n_simulation = 0;
  double mean_experiment = 0.0, mean_simulation = 0.0;  // dz/d
  double se_experiment = 0.0, se_simulation = 0.0;      // dz/d
  double difference = 0.0;                              // mean_simulation - mean_experiment, dz/d
  double combined_se = 0.0;                             // sqrt(se_e^2 + se_s^2), dz/d
  double score = 0.0;                                   // |difference| / combined_se
  bool agree = false;                                   // score <= z quantile of the confidence level
  bool agree_null = false;                              // |difference| <= z * inflation * combined_se, with the seed
                                                        // spread's inflation (= agree without replicas)
};

struct BandComparison {
  double rotations = 0.0;
  double center_experiment = 0.0, center_simulation = 0.0;  // m
  double difference = 0.0;                                  // simulation - experiment, m
  double combined_err = 0.0;                                // sqrt(err_e^2 + err_s^2), m
  bool agree = false;
  bool agree_null = false;  // within z * inflation * combined_err (see SeedSpread)
};

// The seed-spread null. For each quantity both the simulation and a replica measured, the
// difference replica - simulation and its combined uncertainty u (as for experiment vs
// simulation). A family's chance ratio R = sqrt(mean (difference / u)^2) over all such pairs
// says how far chance alone spreads two runs of one scene in units of the uncertainty the
// statistics claim (R ~ 1: the standard errors hold; R >> 1: runs differ by more than their
// errors, e.g. a fitted band centre's error ignores which beads happen to sit where). The
// experiment-simulation verdicts "with the null" widen the criterion by max(1, R): a
// difference agrees when |diff| <= z * max(1, R) * u.
struct SpreadRow {
  std::string family;                      // "drift", "band", "repose"
  std::string where;                       // "z/w 0.10 ... 0.21", "1 rotations", "whole run"
  double x = 0.0;                          // bin centre z/w, rotations, or 0
  double exp_sim = 0.0, exp_sim_u = 0.0;   // simulation - experiment, its u (NaN: not measured)
  std::vector<double> sim_sim, sim_sim_u;  // per replica: replica - simulation, its u (NaN: absent)
};
struct SpreadFamily {
  std::string family;                                   // "drift", "band", "repose"
  std::string unit;                                     // of the differences: "d", "m", "deg"
  std::size_t pairs = 0;                                // sim-sim differences with a finite, positive u
  double chance_ratio = 0.0;                            // R (NaN without pairs)
  double inflation = 1.0;                               // max(1, R); 1 without pairs
  double rms_sim_sim = 0.0;                             // RMS of the replica - simulation differences (unit)
  double rms_exp_sim = 0.0;                             // RMS of the simulation - experiment differences (unit)
  std::size_t compared = 0, agree = 0, agree_null = 0;  // experiment-simulation verdicts
};
struct SeedSpread {
  std::vector<SpreadRow> rows;
  std::vector<SpreadFamily> families;  // drift, band, repose (those with any row)
  const SpreadFamily* Find(const std::string& family) const;
};

struct ResidenceComparison {
  double tau_difference = 0.0, tau_combined_se = 0.0;  // simulation - experiment, 1
  bool tau_agree = false;
  double tau_fl_difference = 0.0, tau_fl_combined_se = 0.0;
  bool tau_fl_agree = false;
  double cycle_difference = 0.0, cycle_combined_se = 0.0;  // (tau + tau_fl)/T
  bool cycle_agree = false;
  bool same_method = true;  // both sides cut the stays alike (a warning otherwise)
};

// One number measured on both sides: simulation - experiment and its combined standard error.
struct ScalarComparison {
  double experiment = 0.0, simulation = 0.0;
  double difference = 0.0, combined_se = 0.0;
  bool agree = false;  // |difference| <= z * combined_se
};

struct Comparison {
  CompareOptions options;
  SideAnalysis experiment, simulation;
  double bin_width_over_w = 0.0;    // common bin width, z/w
  double agreement_quantile = 0.0;  // z: agree when |diff| <= z * combined_se
  bool same_tumbler = true;         // false when both sides give a geometry and they differ
  std::vector<BinComparison> bins;  // bins with >= min_bin_count passes on both sides
  std::size_t bins_agree = 0;
  std::vector<BandComparison> band;  // rotations present on both sides
  std::optional<ResidenceComparison> residence;
  std::optional<ScalarComparison> wall_cycle;  // cycle at the equator, in T (both sides' wall_cycle)
  std::vector<SideAnalysis> replicas;          // options.simulation_replicas, analysed (role "replica")
  std::optional<SeedSpread> spread;            // with at least one replica
  std::vector<std::string> missing;            // both sides' missing, prefixed with the role
  std::vector<std::string> warnings;           // e.g. different tumblers, borrowed geometry
  std::string summary;                         // one line with the numbers

  std::size_t bins_compared() const { return bins.size(); }
};

// Reads and analyses one file. Throws InputError if the file cannot be opened as a tumbler
// store (missing, not HDF5, damaged, foreign). `role` is "experiment" or "simulation".
// `bin_width_over_w` <= 0: derived from the side's own d and w (options.bin_width_d * d / w).
SideAnalysis AnalyzeSide(const std::filesystem::path& path, const std::string& role, const CompareOptions& options,
                         double bin_width_over_w = 0.0, const TumblerInfo* fallback_tumbler = nullptr);

// Several files as one side: tables of the same name are concatenated (their columns must
// match), the tumbler comes from the first file that describes one (a warning when another
// file describes a different one). E.g. the experiment side = tracks.h5 + band.h5 + section.h5.
SideAnalysis AnalyzeSide(const std::vector<std::filesystem::path>& paths, const std::string& role,
                         const CompareOptions& options, double bin_width_over_w = 0.0,
                         const TumblerInfo* fallback_tumbler = nullptr);

// Both sides, one bin grid (width 1.25 d / w of the simulation side when known, else of the
// experiment), the per-bin comparison and the summary. Throws InputError for an unreadable
// file or !options.IsValid.
Comparison Compare(const std::filesystem::path& experiment, const std::filesystem::path& simulation,
                   const CompareOptions& options = {});
Comparison Compare(const std::vector<std::filesystem::path>& experiment,
                   const std::vector<std::filesystem::path>& simulation, const CompareOptions& options = {});

// The tumbler described by a file's /meta (see the header comment); known = false if absent.
TumblerInfo TumblerFromMeta(const FileMeta& meta);

// true when both are known and shape, sizes and fill agree within rel_tol (the tumbler; bead
// size and speed are not compared here). `why` gets the first difference.
bool SameTumbler(const TumblerInfo& a, const TumblerInfo& b, double rel_tol, std::string* why);

}  // namespace tumbler::report
