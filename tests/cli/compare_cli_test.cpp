// `tumbler compare` end to end: synthetic EXP.h5/SIM.h5 written through the store API ->
// report.html (self-contained, figures embedded and beside it) and the JSON summary; bad inputs
// -> clear messages, the report still written (exit 0) or exit 2 for unreadable files.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"
#include "report/synthetic_stores.h"

namespace tumbler::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / ("compare_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

int Count(const std::string& s, const std::string& what) {
  int n = 0;
  for (std::size_t pos = s.find(what); pos != std::string::npos; pos = s.find(what, pos + 1)) ++n;
  return n;
}

TEST(CompareCli, ExperimentSideFromSeveralFiles) {
  const fs::path dir = Dir("multi");
  std::vector<double> z, dz;
  DriftSample(400, 0.9, 1.0, 3.0, 0.07, 0.002, 5, &z, &dz);
  WriteStore(dir / "tracks.h5", SphereMeta(FileKind::kExperiment, 0.14, 0.5, 0.002, 10.0), {PassesTable(z, dz)});
  FileMeta band_meta;
  band_meta.kind = FileKind::kExperiment;
  WriteStore(dir / "band.h5", band_meta, {BandTable({0, 4}, {-0.0305, -0.0386}, {0.001, 0.001})});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10.0),
             {PassesTable(z, dz), BandTable({0, 4}, {-0.0305, -0.0380}, {0.001, 0.001})});
  const CliResult r = RunCli("compare " + Q(dir / "tracks.h5") + " " + Q(dir / "SIM.h5") + " --exp-file " +
                             Q(dir / "band.h5") + " -o " + Q(dir / "r.html") + " --no-figures --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["same_tumbler"].get<bool>());
  EXPECT_GT(j["bins_compared"].get<int>(), 5);
  EXPECT_EQ(j["bins_agree"], j["bins_compared"]);  // the same passes on both sides
  for (const auto& m : j["missing"]) {
    EXPECT_THAT(m.get<std::string>(), Not(HasSubstr("/observations/band: no such table")));
  }
  const std::string html = Slurp(dir / "r.html");
  EXPECT_THAT(html, HasSubstr("band.h5"));
  EXPECT_THAT(html, HasSubstr("tracks.h5"));
  // A missing extra file: one line naming it, exit 2, no report.
  const CliResult bad = RunCli("compare " + Q(dir / "tracks.h5") + " " + Q(dir / "SIM.h5") + " --exp-file " +
                               Q(dir / "nope.h5") + " -o " + Q(dir / "bad.html") + " -q");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("nope.h5"));
  EXPECT_FALSE(fs::exists(dir / "bad.html"));
}

TEST(CompareCli, WritesSelfContainedReportWithFiguresAndNumbers) {
  const fs::path dir = Dir("e2e");
  WritePaperLikePair(dir / "EXP.h5", dir / "SIM.h5");
  const CliResult r =
      RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "report.html") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["report"], (dir / "report.html").string());
  ASSERT_TRUE(fs::exists(dir / "report.html"));

  // Figures beside the report, PNG and PDF, real files.
  for (const char* name : {"drift", "band", "section_band", "master"}) {
    const fs::path png = dir / "report_figures" / (std::string(name) + ".png");
    const fs::path pdf = dir / "report_figures" / (std::string(name) + ".pdf");
    ASSERT_TRUE(fs::exists(png)) << png;
    ASSERT_TRUE(fs::exists(pdf)) << pdf;
    EXPECT_EQ(Slurp(png).substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    EXPECT_EQ(Slurp(pdf).substr(0, 5), "%PDF-");
    EXPECT_GT(fs::file_size(png), 10000u) << png;
  }
  EXPECT_GE(j["figures"].size(), 8u);
  EXPECT_TRUE(fs::exists(dir / "report_figures" / "figures.json"));

  // Self-contained: every image inline, no external URL, no stylesheet or script from outside.
  const std::string html = Slurp(dir / "report.html");
  EXPECT_THAT(html, HasSubstr("<!DOCTYPE html>"));
  EXPECT_EQ(Count(html, "<img "), Count(html, "src=\"data:image/png;base64,"));
  EXPECT_GE(Count(html, "<img "), 4);
  EXPECT_THAT(html, Not(HasSubstr("http://")));
  EXPECT_THAT(html, Not(HasSubstr("https://")));
  EXPECT_THAT(html, Not(HasSubstr("<link")));
  EXPECT_THAT(html, Not(HasSubstr("<script src")));
  // The sections the paper's figures and table need.
  for (const char* s : {"Fig. 8a", "Fig. 5", "Fig. 2", "Table II", "Fig. 12", "lack-of-fit", "synthetic.toml",
                        "friction", "Nothing is missing"}) {
    EXPECT_THAT(html, HasSubstr(s)) << s;
  }

  // Numbers: bins compared, each difference and combined SE consistent.
  const int compared = j["bins_compared"];
  const int agree = j["bins_agree"];
  EXPECT_GE(compared, 20);  // |z/w| < 0.5 with bins of 1.25 d / w = 0.0357: 28 bins
  EXPECT_LE(agree, compared);
  EXPECT_GT(agree, compared / 2);  // same curve within 10 %: most bins agree
  ASSERT_EQ(j["bins"].size(), static_cast<std::size_t>(compared));
  for (const auto& b : j["bins"]) {
    const double diff = b["mean_simulation"].get<double>() - b["mean_experiment"].get<double>();
    EXPECT_NEAR(b["difference"].get<double>(), diff, 1e-12);
    EXPECT_NEAR(b["combined_se"].get<double>(),
                std::hypot(b["se_experiment"].get<double>(), b["se_simulation"].get<double>()), 1e-12);
    EXPECT_EQ(b["agree"].get<bool>(), std::abs(diff) <= 1.959963984540054 * b["combined_se"].get<double>());
  }
  EXPECT_THAT(j["summary"].get<std::string>(), HasSubstr("bins agree"));
  EXPECT_TRUE(j["same_tumbler"].get<bool>());
  // No temporaries left behind.
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_THAT(e.path().filename().string(), Not(HasSubstr("tmp"))) << e.path();
  }
}

TEST(CompareCli, HumanSummaryNamesTheReport) {
  const fs::path dir = Dir("human");
  WritePaperLikePair(dir / "EXP.h5", dir / "SIM.h5");
  const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "out.html") +
                             " --no-figures -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("bins agree"));
  EXPECT_THAT(r.out, HasSubstr("out.html"));
  const std::string html = Slurp(dir / "out.html");
  EXPECT_THAT(html, HasSubstr("figures switched off"));
}

TEST(CompareCli, MissingTableAndDatasetAreReportedNotFatal) {
  const fs::path dir = Dir("missing");
  // Experiment: band only (no passes). Simulation: passes without dz.
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, 0.14, 0.5, 0.002, 10),
             {BandTable({0, 4}, {-0.03, -0.035}, {0.001, 0.001})});
  ObservationTable passes;
  passes.name = tables::kPasses;
  passes.AddReal("z", "m", {0.01, 0.02, 0.03});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10), {passes});
  const CliResult r =
      RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("EXP.h5: /observations/passes: no such table"));
  EXPECT_THAT(r.err, HasSubstr("SIM.h5: /observations/passes/dz: no such dataset"));
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["bins_compared"], 0);
  EXPECT_GE(j["missing"].size(), 2u);
  const std::string html = Slurp(dir / "r.html");
  EXPECT_THAT(html, HasSubstr("What is missing"));
  EXPECT_THAT(html, HasSubstr("/observations/passes/dz: no such dataset"));
  EXPECT_THAT(html, HasSubstr("drift: no bin compared"));
  // The band (experiment only) is still drawn.
  EXPECT_TRUE(fs::exists(dir / "r_figures" / "band.png"));
}

TEST(CompareCli, DifferentTumblersAreFlagged) {
  const fs::path dir = Dir("different");
  std::vector<double> z, dz;
  DriftSample(500, 0.5, 1.0, 3.0, 0.05, 0.002, 5, &z, &dz);
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, 0.10, 0.5, 0.002, 10), {PassesTable(z, dz)});
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10), {PassesTable(z, dz)});
  const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") +
                             " --json --no-figures");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("DIFFERENT TUMBLERS"));
  EXPECT_THAT(r.err, HasSubstr("diameter 10 cm vs 14 cm"));
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["same_tumbler"].get<bool>());
  EXPECT_THAT(Slurp(dir / "r.html"), HasSubstr("different tumblers"));
}

TEST(CompareCli, EmptySideIsReported) {
  const fs::path dir = Dir("empty");
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, 0.14, 0.5, 0.002, 10), {});
  std::vector<double> z, dz;
  DriftSample(2000, 0.9, 1.0, 3.0, 0.07, 0.002, 5, &z, &dz);
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10), {PassesTable(z, dz)});
  const CliResult r =
      RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, HasSubstr("EXP.h5: /observations: no observation tables at all"));
  EXPECT_THAT(Slurp(dir / "r.html"), HasSubstr("empty experiment side"));
  // The simulation alone is still drawn.
  EXPECT_TRUE(fs::exists(dir / "r_figures" / "drift.png"));
}

// The main job's comparison (scripts/main_job.sh): the rendered 8-tracer sample video of the 4 cm
// tumbler (data_samples/rendered/wall_noisy.mp4, 24 rotations: 73 passes) tracked as the main
// job tracks it, against a 2-rotation run of the same tumbler (data_samples/sphere_band.toml):
// the drift is compared bin by bin on at least 8 bins of 1.25 d with at least 2 passes on both
// sides (10 measured; 7 with the 12-rotation sample, whose 27 passes the check rejects). ~35 s.
TEST(CompareCli, TheMainJobsSampleIsComparedOnAtLeastEightBins) {
  const fs::path dir = Dir("main_job");
  const std::string r = std::string(TUMBLER_SOURCE_DIR) + "/data_samples/rendered/";
  std::string colours;  // the renderer's tracer colours, from its truth
  for (const auto& t : nlohmann::json::parse(Slurp(r + "wall_noisy.mp4.truth.json"))["tracers"]) {
    const auto& c = t["rgb"];
    colours += " --tracer-color " + std::to_string(c[0].get<int>()) + "," + std::to_string(c[1].get<int>()) + "," +
               std::to_string(c[2].get<int>());
  }
  const CliResult track = RunCli("track '" + r + "wall_noisy.mp4' --wall-camera '" + r +
                                 "wall_noisy.mp4.wallcam.json' --rpm 30 --fill 0.3" + colours +
                                 " --particle-diameter 0.002 -o " + Q(dir / "tracks.h5") + " -q");
  ASSERT_EQ(track.exit_code, 0) << track.err;
  const CliResult sim = RunCli("sim '" + std::string(TUMBLER_SOURCE_DIR) + "/data_samples/sphere_band.toml' -o " +
                               Q(dir / "sim.h5") + " --threads 1 -q");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const CliResult c = RunCli("compare " + Q(dir / "tracks.h5") + " " + Q(dir / "sim.h5") + " -o " +
                             Q(dir / "report.html") + " --no-figures --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  const auto j = nlohmann::json::parse(c.out);
  EXPECT_TRUE(j["same_tumbler"].get<bool>());
  EXPECT_GE(j["bins_compared"].get<int>(), 8) << j["summary"];
  for (const auto& b : j["bins"]) {
    EXPECT_GE(b["n_experiment"].get<int>(), 2);
    EXPECT_GE(b["n_simulation"].get<int>(), 2);
  }
  // The wall cycle, both sides measured alike: the 8 tracers' single cycles (51 of them, 0.71 +-
  // 0.05 T) and every bead's of the 2-rotation run (~0.75 T), counted with the tracers' cycle.
  ASSERT_TRUE(j.contains("wall_cycle")) << j["summary"];
  const auto& w = j["wall_cycle"];
  ASSERT_TRUE(w.contains("experiment") && w.contains("simulation") && w.contains("comparison")) << w.dump();
  EXPECT_EQ(w["experiment"]["beads"].get<int>(), 8);
  EXPECT_GE(w["experiment"]["intervals"].get<int>(), 30);
  for (const char* side : {"experiment", "simulation"}) {
    EXPECT_GT(w[side]["cycle_equator_over_T"].get<double>(), 0.55) << side;
    EXPECT_LT(w[side]["cycle_equator_over_T"].get<double>(), 0.95) << side;
    EXPECT_GT(w[side]["se_over_T"].get<double>(), 0.0) << side;
  }
  EXPECT_LT(w["simulation"]["se_over_T"].get<double>(), w["experiment"]["se_over_T"].get<double>());
}

TEST(CompareCli, UnreadableFilesExitTwoWithOneLine) {
  const fs::path dir = Dir("bad");
  WritePaperLikePair(dir / "EXP.h5", dir / "SIM.h5");
  std::ofstream(dir / "text.h5") << "not an HDF5 file\n";
  {
    const CliResult r =
        RunCli("compare " + Q(dir / "text.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") + " -q");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_EQ(LineCount(r.err), 1) << r.err;
    EXPECT_THAT(r.err, HasSubstr("text.h5"));
    EXPECT_FALSE(fs::exists(dir / "r.html"));
  }
  {
    const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "nope.h5") + " -o " + Q(dir / "r.html"));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("nope.h5"));
    EXPECT_FALSE(fs::exists(dir / "r.html"));
  }
  {
    const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " +
                               Q(dir / "no_such_folder" / "r.html"));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("does not exist"));
  }
  {
    const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") +
                               " --bench " + Q(dir / "nobench.json"));
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("nobench.json"));
    EXPECT_FALSE(fs::exists(dir / "r.html"));
  }
  {
    const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") +
                               " --confidence 1.5");
    EXPECT_EQ(r.exit_code, 2);
    EXPECT_THAT(r.err, HasSubstr("confidence"));
  }
}

TEST(CompareCli, BenchmarkResultsShowAccuracyAgainstTime) {
  const fs::path dir = Dir("bench");
  WritePaperLikePair(dir / "EXP.h5", dir / "SIM.h5");
  // The older Google Benchmark form (read as one knob) and a knob file with two knobs.
  std::ofstream(dir / "bench.json") << R"({
    "context": {"num_cpus": 2, "mhz_per_cpu": 2400, "date": "2026-12-14", "library_build_type": "release"},
    "benchmarks": [
      {"name": "BM_Centroid", "run_type": "iteration", "iterations": 1000, "real_time": 12.5,
       "cpu_time": 12.4, "time_unit": "us", "rms_px": 0.31},
      {"name": "BM_GaussFit", "run_type": "iteration", "iterations": 100, "real_time": 240.0,
       "cpu_time": 239.0, "time_unit": "us", "rms_px": 0.04},
      {"name": "BM_GaussFit_mean", "run_type": "aggregate", "aggregate_name": "mean",
       "real_time": 250.0, "time_unit": "us", "rms_px": 0.041},
      {"name": "BM_GaussFit_stddev", "run_type": "aggregate", "aggregate_name": "stddev",
       "real_time": 5.0, "time_unit": "us", "rms_px": 0.001}
    ]})";
  std::ofstream(dir / "knobs.json") << R"({"format": "tumbler-knobs", "version": 1, "benchmark": "demo",
    "context": "size: tiny", "knobs": [
     {"key": "dt", "name": "time step", "unit": "s", "time": {"label": "CPU per sim s", "unit": "s/s"},
      "metrics": [{"key": "e", "label": "restitution error", "unit": "%"}],
      "rows": [{"value": "t_c/10", "time": 4.0, "default": true, "metrics": {"e": 0.6}},
               {"value": "t_c/50", "time": 20.0, "metrics": {"e": 0.0325}}]},
     {"key": "m", "name": "method", "unit": "", "time": {"label": "s per frame", "unit": "s"},
      "metrics": [{"key": "rms", "label": "RMS", "unit": "px"}],
      "rows": [{"value": "a", "time": 1e-3, "metrics": {"rms": 0.3}},
               {"value": "b", "time": 2e-3, "metrics": {"rms": 0.1}}]}]})";
  const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "r.html") +
                             " --bench " + Q(dir / "bench.json") + " --bench " + Q(dir / "knobs.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = Slurp(dir / "r.html");
  EXPECT_THAT(html, HasSubstr("BM_GaussFit"));
  EXPECT_THAT(html, HasSubstr(">0.04<"));     // its rms_px in the table
  EXPECT_THAT(html, HasSubstr(">0.00024<"));  // 240 us in s
  EXPECT_THAT(html, HasSubstr(">0.0325<"));
  EXPECT_THAT(html, Not(HasSubstr("BM_GaussFit_stddev")));
  // One figure per knob: 1 from the Google Benchmark file, 2 from the knob file.
  EXPECT_EQ(Count(html, "id=\"fig-knob_"), 3);
  for (const char* f : {"knob_1_bench_bench", "knob_2_demo_dt", "knob_3_demo_m"}) {
    EXPECT_TRUE(fs::exists(dir / "r_figures" / (std::string(f) + ".png"))) << f;
    EXPECT_THAT(html, HasSubstr(std::string("id=\"fig-") + f + "\"")) << f;
  }
  EXPECT_THAT(html, HasSubstr("(default)"));
  // A knob file that breaks the format: one line naming it, exit 2, no report.
  std::ofstream(dir / "bad.json")
      << R"({"format": "tumbler-knobs", "version": 1, "benchmark": "x", "knobs": [{"key": "k"}]})";
  const CliResult bad = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " + Q(dir / "bad.html") +
                               " --bench " + Q(dir / "bad.json") + " -q --no-figures");
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("bad.json: knobs[0]"));
  EXPECT_FALSE(fs::exists(dir / "bad.html"));
}

}  // namespace
}  // namespace tumbler::testing
