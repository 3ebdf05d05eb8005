// Files that open in the researcher's own tools (docs/formats.md): a `tumbler sim` run opened
// in ParaView (pvpython, default reader), checked for H5MD 1.1 conformance (h5py, written from
// the specification), every table into pandas two ways, /meta numbers typed and printed short,
// times as steps x dt, a NaN's meaning on every column that has one, `tumbler observe` warning
// about a table it cannot reproduce, and files written by tumbler 0.1.0 (before this layout)
// still read by info, observe and compare.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <sys/stat.h>

#include "cli/run_cli.h"
#include "tumbler/core/step_time.h"
#include "tumbler/core/store.h"

namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;
using tumbler::testing::RunCli;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

const fs::path kSource = TUMBLER_SOURCE_DIR;
const fs::path kOldRun = kSource / "tests/data/store_v1/run.h5";  // written by tumbler 0.1.0

// A small tumbler with every observer on; `snapshot` s between snapshots.
std::string Scene(const std::string& snapshot) {
  return "seed = 3\n[material]\ndensity = 1308.0\nfriction = 0.5\nrestitution = 0.87\ncollision_time = 1e-4\n"
         "[tumbler]\nshape = \"sphere\"\ndiameter = 0.02\nrpm = 30.0\nfill = 0.3\n"
         "[particles]\ndiameter = 0.002\ntracer_diameter = 0.003\nband = [-0.003, 0.0]\n"
         "[fill]\nsettle_speed = 0.02\nsettle_max_time = 0.15\n"
         "[integration]\nsteps_per_collision = 10\nduration = 0.2\n"
         "[observe]\npasses = true\nresidence = true\nrepose = true\nfield = { bin = 1.3, every = 100 }\n"
         "band_rotations = [0, 0.1]\nsections = [0.0]\n"
         "[output]\nsnapshot_interval = " +
         snapshot + "\n";
}

fs::path Sim(const fs::path& d, const std::string& snapshot) {
  std::ofstream(d / "scene.toml") << Scene(snapshot);
  const auto r = RunCli("sim '" + (d / "scene.toml").string() + "' -o '" + (d / "run.h5").string() + "' -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return d / "run.h5";
}

// One run for the read-only tests of this process (snapshots every 0.02 s: 11 frames of 181
// beads), in a folder of the test's own: ctest runs each test in a process of its own, side
// by side.
const fs::path& SharedRun() {
  static const fs::path run =
      Sim(Dir(std::string("files_run_") + ::testing::UnitTest::GetInstance()->current_test_info()->name()), "0.02");
  return run;
}

struct Shell {
  int code = -1;
  std::string out;
};
Shell Sh(const std::string& cmd) {
  const fs::path out = fs::path(TUMBLER_TEST_TMP) / ("files_sh_" + std::to_string(::getpid()));
  const int status = std::system((cmd + " >'" + out.string() + "' 2>&1").c_str());
  Shell s;
  s.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  s.out = tumbler::testing::Slurp(out);
  fs::remove(out);
  return s;
}

std::string Py(const std::string& script) {
  return "/usr/bin/python3 '" + (kSource / "tests/cli" / script).string() + "'";
}

TEST(FilesCli, RunOpensInParaViewWithTheDefaultReader) {
  if (!fs::exists("/usr/bin/pvpython"))
    GTEST_SKIP() << "no /usr/bin/pvpython (scripts/setup.sh installs python3-paraview)";
  const fs::path run = fs::absolute(SharedRun());
  fs::path xdmf = run;
  xdmf.replace_extension(".xdmf");
  const Shell s = Sh("/usr/bin/pvpython --no-mpi '" + (kSource / "tests/cli/paraview_open.py").string() + "' '" +
                     xdmf.string() + "' '" + run.string() + "'");
  EXPECT_EQ(s.code, 0) << s.out;
  EXPECT_THAT(s.out, HasSubstr("PASS default reader (Xdmf3ReaderS): 11 steps, 181 beads"));
  EXPECT_THAT(s.out, HasSubstr("PASS Xdmf3ReaderT"));
  for (const char* warning : {"Skipping", "Warning", "ERR", "HDF5-DIAG", "FAIL"})
    EXPECT_THAT(s.out, Not(HasSubstr(warning))) << s.out;
}

TEST(FilesCli, RunIsH5md11AsTheSpecificationSays) {
  const Shell s = Sh(Py("h5md_conformance.py") + " '" + SharedRun().string() + "'");
  EXPECT_EQ(s.code, 0) << s.out;
  EXPECT_THAT(s.out, HasSubstr(", 0 failed"));
  for (const char* code :
       {"H1", "H2", "H3", "M1", "U1", "U2", "U3", "U4", "B1", "B2", "B3", "T1", "T2", "T3", "P1", "P2", "P3", "P4"})
    EXPECT_THAT(s.out, HasSubstr(std::string("PASS ") + code)) << s.out;
  // The checker fails where a file is not: tumbler 0.1.0 wrote units without the units module,
  // as variable-length strings, one of them 'm/s'.
  const Shell old = Sh(Py("h5md_conformance.py") + " '" + kOldRun.string() + "'");
  EXPECT_EQ(old.code, 1) << old.out;
  EXPECT_THAT(old.out, HasSubstr("FAIL U1"));
  EXPECT_THAT(old.out, HasSubstr("FAIL U2"));
  EXPECT_THAT(old.out, HasSubstr("'m/s'"));
  EXPECT_THAT(old.out, HasSubstr("FAIL H2"));
}

TEST(FilesCli, EveryTableLoadsInPandasByTheHelperAndByCsv) {
  const Shell s = Sh(Py("pandas_tables.py") + " '" + std::string(TUMBLER_BIN) + "' '" + SharedRun().string() + "'");
  EXPECT_EQ(s.code, 0) << s.out;
  for (const char* t :
       {"passes", "wall_residence", "residence", "free_surface", "field_grid", "trajectory_0", "section_band", "band"})
    EXPECT_THAT(s.out, HasSubstr(std::string("PASS ") + t + ":")) << s.out;
  EXPECT_THAT(s.out, HasSubstr("ok:bool"));
  EXPECT_THAT(s.out, HasSubstr("left_at_wall:bool"));

  // Known values through both ways, bitwise: NaN, -0.0, a subnormal, 0.1, integers, booleans.
  const fs::path d = Dir("files_pandas_known");
  {
    tumbler::StoreWriter w(d / "known.h5");
    tumbler::FileMeta m;
    m.kind = tumbler::FileKind::kExperiment;
    w.WriteMeta(m);
    tumbler::ObservationTable t;
    t.name = "detections";
    t.AddInteger("frame", "1", {0, 1, 2, -5});
    t.AddReal("x", "px", {0.1, -0.0, 4.9e-324, 1.0}).nan_meaning = "";
    t.AddReal("z", "m", {std::nan(""), 1e300, -2.5, 3.0}).nan_meaning = "no wall point";
    t.AddBool("wall_ok", {0, 1, 1, 0});
    w.WriteTable(t);
    w.Commit();
  }
  std::ofstream(d / "known.json") << R"({"table": "detections", "columns": {
    "frame": {"dtype": "int64", "values": [0, 1, 2, -5]},
    "x": {"dtype": "float64", "values": [0.1, -0.0, 4.9e-324, 1.0]},
    "z": {"dtype": "float64", "values": [null, 1e300, -2.5, 3.0]},
    "wall_ok": {"dtype": "bool", "values": [false, true, true, false]}}})";
  const Shell k = Sh(Py("pandas_tables.py") + " '" + std::string(TUMBLER_BIN) + "' '" + (d / "known.h5").string() +
                     "' '" + (d / "known.json").string() + "'");
  EXPECT_EQ(k.code, 0) << k.out;
  EXPECT_THAT(k.out, HasSubstr("PASS detections: the known values, bitwise, through both"));
}

TEST(FilesCli, EveryNanInARunsTablesSaysWhatItMeans) {
  const tumbler::StoreReader r(SharedRun());
  int nan_columns = 0;
  for (const std::string& name : r.table_names()) {
    const tumbler::ObservationTable t = r.ReadTable(name);
    for (const tumbler::Column& c : t.columns) {
      if (c.type != tumbler::ColumnType::kFloat64) continue;
      bool any = false;
      for (double v : c.real) any = any || std::isnan(v);
      if (!any) continue;
      ++nan_columns;
      EXPECT_FALSE(c.nan_meaning.empty()) << name << "." << c.name << " holds NaN and says nothing of what it means";
    }
  }
  // wall_residence.tau_fl_over_T ends in NaN for every bead whose last stay ran into the run's
  // end; a check that saw no NaN at all would prove nothing.
  EXPECT_GE(nan_columns, 1);
}

TEST(FilesCli, TimesAreStepsTimesDtAndMetaNumbersAreTyped) {
  const tumbler::StoreReader r(SharedRun());
  const auto& ex = r.meta().extra;
  ASSERT_TRUE(ex.at("dt").is_number());
  EXPECT_EQ(ex.at("dt").real(), 1e-5);
  EXPECT_EQ(ex.at("tumbler.diameter").real(), 0.02);
  EXPECT_EQ(ex.at("particles").kind(), tumbler::MetaValue::Kind::kInteger);
  const std::int64_t start = *ex.at("rotation_start_step").Integer();
  const std::vector<std::int64_t> steps = r.steps();
  const std::vector<double> times = r.times();
  ASSERT_EQ(times.size(), 11u);
  for (std::size_t i = 0; i < times.size(); ++i) EXPECT_EQ(times[i], tumbler::StepTime(steps[i] - start, 1e-5)) << i;
  EXPECT_EQ(times.back(), 0.2);  // the scene's duration, exactly
  EXPECT_EQ(times[5], 0.1);
  EXPECT_EQ(steps.front(), start);

  const auto info = RunCli("info '" + SharedRun().string() + "'");
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_THAT(info.out, HasSubstr("meta dt = 1e-05\n"));
  EXPECT_THAT(info.out, HasSubstr("meta tumbler.diameter = 0.02\n"));
  EXPECT_THAT(info.out, HasSubstr("t = 0 .. 0.2 s"));
  const auto j = nlohmann::json::parse(RunCli("info '" + SharedRun().string() + "' --json").out);
  EXPECT_TRUE(j["extra"]["dt"].is_number_float());
  EXPECT_EQ(j["extra"]["dt"].get<double>(), 1e-5);
  EXPECT_TRUE(j["extra"]["seed"].is_number_integer());
  // The author is the person: --author, else $TUMBLER_AUTHOR, else the login name.
  const fs::path d = Dir("files_author");
  std::ofstream(d / "scene.toml") << Scene("0.1");
  ASSERT_EQ(
      RunCli("--author 'Ada Lovelace' sim '" + (d / "scene.toml").string() + "' -o '" + (d / "a.h5").string() + "' -q")
          .exit_code,
      0);
  EXPECT_THAT(Sh("h5dump -a /h5md/author/name '" + (d / "a.h5").string() + "'").out, HasSubstr("\"Ada Lovelace\""));
}

TEST(FilesCli, ObserveWarnsWhenItCannotReproduceAStoredTable) {
  // Snapshots every 0.05 s while the inline observers sample every 0.01-0.04 s: /meta says so,
  // and `tumbler observe` cannot give the same tables from the 5 stored frames.
  const fs::path coarse = Sim(Dir("files_observe_coarse"), "0.05");
  {
    const tumbler::StoreReader r(coarse);
    EXPECT_EQ(r.frame_count(), 5u);
    EXPECT_EQ(r.meta().extra.at("observer.passes.from").ToText(), "inline");
    EXPECT_GT(*r.meta().extra.at("observer.passes.frames").Integer(), 5);
    EXPECT_GT(*r.meta().extra.at("observer.passes.frames_not_stored").Integer(), 0);
  }
  auto o = RunCli("observe '" + coarse.string() + "' --json -q");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const auto j = nlohmann::json::parse(o.out);
  std::string warnings;
  for (const auto& w : j["warnings"]) warnings += w.get<std::string>() + "\n";
  EXPECT_THAT(warnings, HasSubstr("the stored table cannot be reproduced from the 5 stored snapshots"));
  EXPECT_THAT(warnings, HasSubstr("it was computed during the run from"));
  EXPECT_THAT(warnings, HasSubstr("not stored"));
  {
    const tumbler::StoreReader r(coarse);  // now the file's tables are the snapshots' own
    EXPECT_EQ(r.meta().extra.at("observer.passes.from").ToText(), "snapshots");
    EXPECT_EQ(r.meta().extra.at("observer.passes.frames_not_stored").Integer(), 0);
  }
  // Observing it again reproduces every table: no warning.
  o = RunCli("observe '" + coarse.string() + "' --json -q");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  for (const auto& w : nlohmann::json::parse(o.out)["warnings"])
    EXPECT_THAT(w.get<std::string>(), Not(HasSubstr("cannot be reproduced")));
}

TEST(FilesCli, FilesWrittenBeforeThisLayoutStillWork) {
  const fs::path d = Dir("files_old");
  fs::copy_file(kOldRun, d / "old.h5");
  auto r = RunCli("info '" + (d / "old.h5").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("snapshots: 4 frames of 121 particles"));
  EXPECT_THAT(r.out, HasSubstr("meta dt = 1e-05\n"));  // 1.0000000000000001e-05 in the file
  EXPECT_THAT(r.out, HasSubstr("meta tumbler.diameter = 0.02\n"));
  r = RunCli("info '" + (d / "old.h5").string() + "' --table free_surface --csv");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("time,angle,height,columns,surface_vx,rms,ok\n"));
  // observe in place: the old layout is kept, the tables are rewritten in the new types.
  r = RunCli("observe '" + (d / "old.h5").string() + "' -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  {
    const tumbler::StoreReader rd(d / "old.h5");
    EXPECT_EQ(rd.frame_count(), 4u);
    EXPECT_EQ(rd.ReadTable("free_surface").Find("ok")->type, tumbler::ColumnType::kBool);
  }
  fs::path xdmf = d / "old.xdmf";
  EXPECT_TRUE(fs::exists(xdmf));  // the Xdmf3 sidecar is written for it too
  // compare: an old run against a new one.
  r = RunCli("compare '" + kOldRun.string() + "' '" + SharedRun().string() + "' -o '" + (d / "report.html").string() +
             "' -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(tumbler::testing::Slurp(d / "report.html"), HasSubstr("tumbler.diameter = 0.02<br>"));
}

}  // namespace
