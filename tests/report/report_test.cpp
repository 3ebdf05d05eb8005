// The HTML report: encoding pieces against their standards, benchmark reading, the figure data,
// and WriteReport end to end (figures through Debian's /usr/bin/python3 + matplotlib).
#include "tumbler/report/report.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "report/synthetic_stores.h"
#include "tumbler/core/error.h"
#include "tumbler/core/markup.h"

namespace tumbler::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / ("report_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Slurp(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(Report, Base64MatchesRfc4648TestVectors) {
  // RFC 4648, section 10.
  EXPECT_EQ(report::Base64Encode(""), "");
  EXPECT_EQ(report::Base64Encode("f"), "Zg==");
  EXPECT_EQ(report::Base64Encode("fo"), "Zm8=");
  EXPECT_EQ(report::Base64Encode("foo"), "Zm9v");
  EXPECT_EQ(report::Base64Encode("foob"), "Zm9vYg==");
  EXPECT_EQ(report::Base64Encode("fooba"), "Zm9vYmE=");
  EXPECT_EQ(report::Base64Encode("foobar"), "Zm9vYmFy");
  EXPECT_EQ(report::Base64Encode(std::string("\xff\xfe\x00", 3)), "//4A");
}

TEST(Report, EscapeMarkupNeutralisesMarkup) {
  EXPECT_EQ(EscapeMarkup("<a href=\"x\">&'</a>"), "&lt;a href=&quot;x&quot;&gt;&amp;&#39;&lt;/a&gt;");
}

TEST(Report, EmbeddedScriptIsTheSourceFiguresPy) {
  EXPECT_EQ(report::EmbeddedFigureScript(), Slurp(fs::path(TUMBLER_SOURCE_DIR) / "report" / "figures.py"));
}

TEST(Report, ReadsGoogleBenchmarkJsonAndPlainRowsAsOneKnob) {
  const fs::path dir = Dir("bench");
  std::ofstream(dir / "gb.json") << R"({"context": {"num_cpus": 2, "date": "today"},
    "benchmarks": [
     {"name": "BM_A", "run_type": "iteration", "iterations": 10, "real_time": 1500,
      "cpu_time": 1400, "time_unit": "ms", "rms_px": 0.2, "items_per_second": 5},
     {"name": "BM_A_mean", "run_type": "aggregate", "aggregate_name": "mean",
      "real_time": 2, "time_unit": "s", "bias_px": 0.01},
     {"name": "BM_A_stddev", "run_type": "aggregate", "aggregate_name": "stddev",
      "real_time": 2, "time_unit": "s"}]})";
  const report::BenchResults gb = report::ReadBench(dir / "gb.json");
  EXPECT_EQ(gb.form, "google-benchmark");
  ASSERT_EQ(gb.knobs.size(), 1u);
  const report::Knob& k = gb.knobs[0];
  ASSERT_EQ(k.rows.size(), 2u);
  EXPECT_EQ(k.rows[0].value, "BM_A");
  EXPECT_DOUBLE_EQ(k.rows[0].time, 1.5);
  EXPECT_DOUBLE_EQ(k.rows[0].metrics.at("rms_px"), 0.2);
  ASSERT_EQ(k.rows[0].extra.size(), 1u);
  EXPECT_EQ(k.rows[0].extra[0].first, "items_per_second");
  EXPECT_DOUBLE_EQ(k.rows[1].time, 2.0);
  EXPECT_DOUBLE_EQ(k.rows[1].metrics.at("bias_px"), 0.01);
  ASSERT_EQ(k.metrics.size(), 2u);  // rms_px, bias_px
  EXPECT_EQ(k.time_unit, "s");
  EXPECT_THAT(gb.context, HasSubstr("2 CPUs"));

  std::ofstream(dir / "rows.json") << R"({"rows": [{"method": "dem", "wall_seconds": 3.5, "err_rel": 0.01}]})";
  const report::BenchResults rows = report::ReadBench(dir / "rows.json");
  ASSERT_EQ(rows.knobs.size(), 1u);
  ASSERT_EQ(rows.knobs[0].rows.size(), 1u);
  EXPECT_EQ(rows.knobs[0].rows[0].value, "dem");
  EXPECT_DOUBLE_EQ(rows.knobs[0].rows[0].time, 3.5);
  EXPECT_DOUBLE_EQ(rows.knobs[0].rows[0].metrics.at("err_rel"), 0.01);

  std::ofstream(dir / "bad.json") << "name time\nBM_A 3 ms\n";
  EXPECT_THROW(report::ReadBench(dir / "bad.json"), InputError);
  EXPECT_THROW(report::ReadBench(dir / "absent.json"), InputError);
}

// A knob file as bench/knob_file.h writes it (docs/formats.md).
const char* const kKnobFile = R"({"format": "tumbler-knobs", "version": 1, "benchmark": "demo",
  "context": "machine: test; size: tiny",
  "knobs": [
   {"key": "dt", "name": "time step", "unit": "s", "time": {"label": "CPU per sim s", "unit": "s/s"},
    "metrics": [{"key": "e", "label": "restitution error", "unit": "%", "kind": "error"},
                {"key": "beta", "label": "repose", "unit": "deg", "kind": "value"}],
    "rows": [{"value": "t_c/10", "time": 4.0, "default": true, "metrics": {"e": 0.6, "beta": 24.0},
              "ci": {"beta": 0.5}, "extra": {"dt_s": 1e-5}, "note": "sample"},
             {"value": "t_c/50", "time": 20.0, "metrics": {"e": 0.03, "beta": null}},
             {"value": "engine", "time": 1.0, "reference": true, "metrics": {}}]},
   {"key": "method", "name": "method", "unit": "", "time": {"label": "s per frame", "unit": "s"},
    "metrics": [{"key": "rms", "label": "RMS", "unit": "px"}],
    "rows": [{"value": "a", "time": 1e-3, "metrics": {"rms": 0.3}}]}]})";

TEST(Report, ReadsKnobFilesAndNamesTheFaultyPlace) {
  const fs::path dir = Dir("knobs");
  std::ofstream(dir / "k.json") << kKnobFile;
  const report::BenchResults b = report::ReadBench(dir / "k.json");
  EXPECT_EQ(b.form, "knobs");
  EXPECT_EQ(b.benchmark, "demo");
  EXPECT_EQ(b.context, "machine: test; size: tiny");
  ASSERT_EQ(b.knobs.size(), 2u);
  const report::Knob& k = b.knobs[0];
  EXPECT_EQ(k.key, "dt");
  EXPECT_EQ(k.time_unit, "s/s");
  ASSERT_EQ(k.metrics.size(), 2u);
  EXPECT_EQ(k.metrics[1].kind, "value");
  EXPECT_EQ(k.metrics[0].kind, "error");
  ASSERT_EQ(k.rows.size(), 3u);
  EXPECT_TRUE(k.rows[0].is_default);
  EXPECT_FALSE(k.rows[1].is_default);
  EXPECT_TRUE(k.rows[2].reference);
  EXPECT_DOUBLE_EQ(k.rows[0].ci.at("beta"), 0.5);
  EXPECT_TRUE(std::isnan(k.rows[1].metrics.at("beta")));
  EXPECT_EQ(k.rows[0].note, "sample");
  EXPECT_EQ(b.knobs[1].metrics[0].kind, "error");  // the default kind

  auto broken = [&](const std::string& from, const std::string& to, const std::string& where) {
    std::string text = kKnobFile;
    const auto p = text.find(from);
    ASSERT_NE(p, std::string::npos) << from;
    text.replace(p, from.size(), to);
    std::ofstream(dir / "broken.json") << text;
    try {
      report::ReadBench(dir / "broken.json");
      ADD_FAILURE() << "accepted: " << to;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), HasSubstr("broken.json"));
      EXPECT_THAT(e.what(), HasSubstr(where)) << e.what();
    }
  };
  broken("\"tumbler-knobs\"", "\"other\"", "format");
  broken("\"version\": 1", "\"version\": 2", "version");
  broken("{\"e\": 0.03, \"beta\": null}", "{\"e\": 0.03, \"gamma\": 1}", "knobs[0].rows[1].metrics.gamma");
  broken("\"time\": 20.0, \"metrics\"", "\"time\": 20.0, \"default\": true, \"metrics\"", "at most one");
  broken("\"kind\": \"value\"", "\"kind\": \"guess\"", "knobs[0].metrics[1].kind");
  broken("\"time\": 4.0", "\"time\": \"fast\"", "knobs[0].rows[0].time");
}

TEST(Report, NamesInputsRelativeToTheReportOrByFileName) {
  const fs::path dir = Dir("namer");
  fs::create_directories(dir / "report" / "in");
  fs::create_directories(dir / "elsewhere");
  const report::PathNamer namer(dir / "report");
  EXPECT_EQ(namer.Name(dir / "report" / "in" / "a.h5"), "in/a.h5");
  EXPECT_EQ(namer.Name(dir / "report" / "b.json"), "b.json");
  EXPECT_EQ(namer.Name(dir / "elsewhere" / "c.h5"), "c.h5");
  EXPECT_EQ(namer.Name(dir / "report" / ".." / "elsewhere" / "c.h5"), "c.h5");
  // In free text: every path of this machine, none of an HDF5 file's datasets or units.
  const std::string abs = fs::absolute(dir / "elsewhere" / "c.h5").string();
  EXPECT_EQ(namer.Scrub("cannot read " + abs + ": no such file"), "cannot read c.h5: no such file");
  EXPECT_EQ(namer.Scrub("file=" + fs::absolute(dir / "report" / "in" / "a.h5").string() + "."), "file=in/a.h5.");
  EXPECT_EQ(namer.Scrub("tracks.h5: /observations/passes/z: unit 'm/s'"),
            "tracks.h5: /observations/passes/z: unit 'm/s'");
  EXPECT_EQ(namer.Scrub("/meta source [tumbler]"), "/meta source [tumbler]");
}

class WriteReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    // One folder per test: ctest runs the tests of a suite in parallel processes.
    dir_ = Dir(std::string("write_") + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    WritePaperLikePair(dir_ / "EXP.h5", dir_ / "SIM.h5");
    comparison_ = report::Compare(dir_ / "EXP.h5", dir_ / "SIM.h5");
  }
  fs::path dir_;
  report::Comparison comparison_;
};

TEST_F(WriteReportTest, FigureDataCarriesTheComparisonNumbers) {
  const auto j = nlohmann::json::parse(report::FigureDataJson(comparison_, {}));
  const auto& bins = j["drift"]["experiment"]["bins"];
  ASSERT_EQ(bins["x"].size(), comparison_.experiment.bins.size());
  for (std::size_t i = 0; i < comparison_.experiment.bins.size(); ++i) {
    EXPECT_DOUBLE_EQ(bins["mean"][i].get<double>(), comparison_.experiment.bins[i].mean);
    EXPECT_DOUBLE_EQ(bins["x"][i].get<double>(), comparison_.experiment.bins[i].center);
  }
  // All 900 experiment passes are drawn; the 20000 simulated ones are thinned to <= max_points.
  EXPECT_EQ(j["drift"]["experiment"]["points"]["x"].size(), 900u);
  EXPECT_LE(j["drift"]["simulation"]["points"]["x"].size(), comparison_.options.max_points);
  // Pole bounds for w = 7 cm, d = 2 mm: dz/d <= (1 - z/w) w/d, 70 at z = -w.
  EXPECT_DOUBLE_EQ(j["drift"]["bounds"]["upper"][0].get<double>(), 70.0);
  EXPECT_EQ(j["band"]["experiment"]["center_cm"].size(), 4u);
  EXPECT_NEAR(j["band"]["experiment"]["center_cm"][1].get<double>(), -3.86, 1e-12);
}

TEST_F(WriteReportTest, WritesHtmlAndFiguresAtomically) {
  report::ReportOptions o;
  o.output = dir_ / "r.html";
  const report::ReportSummary s = report::WriteReport(comparison_, o);
  EXPECT_EQ(s.figures_dir, dir_ / "r_figures");
  EXPECT_THAT(s.figure_names, ::testing::IsSupersetOf({"drift", "band", "section_band", "master"}));
  for (const auto& f : s.figures) EXPECT_TRUE(fs::exists(f)) << f;
  const std::string html = Slurp(o.output);
  EXPECT_THAT(html, HasSubstr("id=\"fig-drift\""));
  EXPECT_THAT(html, HasSubstr("data:image/png;base64,"));
  EXPECT_THAT(html, Not(HasSubstr("http")));
  EXPECT_THAT(html, HasSubstr(EscapeMarkup(comparison_.summary)));
  // Nothing temporary left beside the output.
  for (const auto& e : fs::directory_iterator(dir_)) {
    EXPECT_THAT(e.path().filename().string(), Not(HasSubstr("tmp"))) << e.path();
  }
}

TEST_F(WriteReportTest, WithoutPythonTheReportStillSaysWhatIsMissing) {
  report::ReportOptions o;
  o.output = dir_ / "nopy.html";
  o.python = (dir_ / "no_such_python").string();
  const report::ReportSummary s = report::WriteReport(comparison_, o);
  EXPECT_TRUE(s.figures.empty());
  bool named = false;
  for (const auto& m : s.missing) named = named || m.find("no_such_python") != std::string::npos;
  EXPECT_TRUE(named);
  const std::string html = Slurp(o.output);
  EXPECT_THAT(html, HasSubstr("What is missing"));
  EXPECT_THAT(html, HasSubstr("not available"));
  EXPECT_THAT(html, Not(HasSubstr("<img ")));
}

// A run in the 4 cm sample tumbler at 30 rpm: the paper's drift (14 cm, 50 %, 10 rpm) is still
// drawn, dimensionless, with the differences named; its band centres (lengths in a 14 cm tumbler)
// are not; --no-paper draws none.
TEST(Report, PaperSeriesNamesWhereTheRunsConditionsDiffer) {
  const fs::path dir = Dir("paper_differs");
  std::vector<double> z, dz;
  DriftSample(2000, 0.9, 1.0, 3.0, 0.0183, 0.002, 5, &z, &dz);
  for (const char* name : {"EXP.h5", "SIM.h5"}) {
    WriteStore(dir / name,
               SphereMeta(name[0] == 'E' ? FileKind::kExperiment : FileKind::kSimulation, 0.04, 0.3, 0.002, 30.0),
               {PassesTable(z, dz), BandTable({0, 1}, {-0.005, -0.006}, {1e-4, 1e-4})});
  }
  const report::Comparison c = report::Compare(dir / "EXP.h5", dir / "SIM.h5");
  const auto j = nlohmann::json::parse(report::FigureDataJson(c, {}));
  ASSERT_TRUE(j["drift"].contains("paper"));
  const auto& diff = j["drift"]["paper"]["differs"];
  ASSERT_EQ(diff.size(), 3u) << diff.dump();
  EXPECT_THAT(diff[0].get<std::string>(), HasSubstr("D 4 cm vs the paper's 14 cm"));
  EXPECT_THAT(diff[1].get<std::string>(), HasSubstr("f 30 % vs the paper's 50 %"));
  EXPECT_THAT(diff[2].get<std::string>(), HasSubstr("30 rpm vs the paper's 10 rpm"));
  EXPECT_FALSE(j["band"].contains("paper"));
  report::ReportOptions o;
  o.output = dir / "r.html";
  o.draw_figures = false;
  report::WriteReport(c, o);
  const std::string html = Slurp(o.output);
  EXPECT_THAT(html, HasSubstr("D 4 cm vs the paper&#39;s 14 cm"));
  EXPECT_THAT(html, HasSubstr("not drawn: lengths of a 14 cm tumbler"));
  const auto none = nlohmann::json::parse(report::FigureDataJson(c, {}, false));
  EXPECT_FALSE(none["drift"].contains("paper"));
}

// A double-cone run gets the cones' statements (0 at the equator, the maximum at z/w 0.25 of
// the size the text gives for its D_e) as points, not the sphere's curve.
TEST(Report, DoubleConeRunIsDrawnAgainstTheConesValues) {
  const fs::path dir = Dir("paper_cone");
  std::vector<double> z, dz;
  DriftSample(2000, 0.9, 1.0, 3.0, 0.0183, 0.002, 5, &z, &dz);
  auto cone_meta = [](FileKind kind, double de) {
    FileMeta m = SphereMeta(kind, 0.0, 0.3, 0.002, 30.0);
    m.extra.erase("tumbler.diameter");
    m.extra["tumbler.shape"] = "double-cone";
    m.extra["tumbler.equator_diameter"] = std::to_string(de);
    m.extra["tumbler.pole_diameter"] = "0.025";
    m.extra["tumbler.width"] = "0.15";
    return m;
  };
  for (double de : {0.12, 0.06}) {
    for (const char* name : {"EXP.h5", "SIM.h5"}) {
      WriteStore(dir / name, cone_meta(name[0] == 'E' ? FileKind::kExperiment : FileKind::kSimulation, de),
                 {PassesTable(z, dz)});
    }
    const report::Comparison c = report::Compare(dir / "EXP.h5", dir / "SIM.h5");
    const auto j = nlohmann::json::parse(report::FigureDataJson(c, {}));
    ASSERT_TRUE(j["drift"].contains("paper")) << de;
    const auto& p = j["drift"]["paper"];
    EXPECT_TRUE(p.value("points", false));
    ASSERT_EQ(p["x"].size(), 3u);
    EXPECT_DOUBLE_EQ(p["x"][2].get<double>(), 0.25);
    EXPECT_DOUBLE_EQ(p["y"][1].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(p["y"][0].get<double>(), -p["y"][2].get<double>());
    EXPECT_THAT(p["label"].get<std::string>(), HasSubstr("Fig. 10"));
    if (de == 0.12) {
      EXPECT_NEAR(p["y"][2].get<double>(), 0.5 * (1.2 / 1.8 + 1.2), 1e-9);  // halfway along the line
      EXPECT_TRUE(p["differs"].empty()) << p["differs"].dump();
      EXPECT_THAT(p["label"].get<std::string>(), HasSubstr("double-cone D_e = 12 cm, f = 30 %"));
    } else {  // below the paper's 8 cm: the 8 cm value, the difference named
      EXPECT_NEAR(p["y"][2].get<double>(), 1.2 / 1.8 - 2 * (1.2 - 1.2 / 1.8) / 4, 1e-9);
      ASSERT_EQ(p["differs"].size(), 1u) << p["differs"].dump();
      EXPECT_THAT(p["differs"][0].get<std::string>(), HasSubstr("D 6 cm vs the paper's 8 cm"));
    }
  }
}

// A simulation side with a `tumbler trajectory` table: the trajectory figure and section (the
// paper's Figs. 6 and 9), lengths in cm, time in rotations, the passes counted.
TEST(Report, TrajectoryOfTheSimulationIsDrawnWithItsPasses) {
  const fs::path dir = Dir("trajectory");
  std::vector<double> z, dz;
  DriftSample(2000, 0.9, 1.0, 3.0, 0.07, 0.002, 5, &z, &dz);
  WriteStore(dir / "EXP.h5", SphereMeta(FileKind::kExperiment, 0.14, 0.5, 0.002, 30.0), {PassesTable(z, dz)});
  // Three loops of a 2 cm circle in 6 s (30 rpm: 3 rotations), drifting 1 mm along z per loop.
  ObservationTable tr, tp;
  tr.name = "trajectory";
  tp.name = "trajectory_passes";
  std::vector<double> t, x, y, zz, pt;
  for (int i = 0; i <= 300; ++i) {
    const double ti = 6.0 * i / 300, a = std::numbers::pi * ti;
    t.push_back(ti);
    x.push_back(0.02 * std::sin(a));
    y.push_back(-0.02 * std::cos(a));
    zz.push_back(0.03 + 0.0005 * ti);
  }
  for (double ti : {1.0, 3.0, 5.0}) pt.push_back(ti);
  tr.AddReal("t", "s", t);
  tr.AddReal("x", "m", x);
  tr.AddReal("y", "m", y);
  tr.AddReal("z", "m", zz);
  tr.attributes["start_from"] = "under the axis at z/W = 0.53";
  tp.AddReal("t", "s", pt);
  WriteStore(dir / "SIM.h5", SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 30.0), {PassesTable(z, dz), tr, tp});
  const report::Comparison c = report::Compare(dir / "EXP.h5", dir / "SIM.h5");
  ASSERT_TRUE(c.simulation.trajectory.has_value());
  EXPECT_FALSE(c.experiment.trajectory.has_value());
  const auto j = nlohmann::json::parse(report::FigureDataJson(c, {}));
  ASSERT_TRUE(j.contains("trajectory"));
  const auto& s = j["trajectory"]["simulation"];
  EXPECT_EQ(s["passes"].get<int>(), 3);
  EXPECT_NEAR(s["rotations"].back().get<double>(), 3.0, 1e-12);
  EXPECT_NEAR(s["pass_rotations"][1].get<double>(), 1.5, 1e-12);
  EXPECT_NEAR(s["z_cm"][0].get<double>(), 3.0, 1e-12);
  EXPECT_NEAR(s["y_cm"][0].get<double>(), -2.0, 1e-12);
  report::ReportOptions o;
  o.output = dir / "r.html";
  const report::ReportSummary sum = report::WriteReport(c, o);
  EXPECT_THAT(sum.figure_names, ::testing::Contains("trajectory"));
  const std::string html = Slurp(o.output);
  EXPECT_THAT(html, HasSubstr("id=\"fig-trajectory\""));
  EXPECT_THAT(html, HasSubstr("Simulation: 3 passes in 3 rotations, from under the axis at z/W = 0.53"));
}

TEST_F(WriteReportTest, RefusesAMissingFolder) {
  report::ReportOptions o;
  o.output = dir_ / "absent" / "r.html";
  EXPECT_THROW(report::WriteReport(comparison_, o), InputError);
}

}  // namespace
}  // namespace tumbler::testing
