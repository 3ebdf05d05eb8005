// LIGGGHTS text dumps: columns by name, frames ordered by timestep (several per file or one
// file per frame), atoms by id, clear file:line errors, and the H5MD store written from them.
#include "tumbler/sim/liggghts_import.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "tumbler/core/error.h"
#include "tumbler/core/store.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / ("liggghts_import_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

struct Atom {
  long id;
  int type;
  double x, y, z, vx, vy, vz, wx, wy, wz, r;
};

// A frame in LIGGGHTS's layout with the columns in a deliberately unusual order.
std::string DumpText(long step, const std::vector<Atom>& atoms) {
  std::string s = fmt::format("ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n{}\n", step, atoms.size());
  s += "ITEM: BOX BOUNDS ff ff ff\n-0.02 0.02\n-0.02 0.02\n-0.02 0.02\n";
  s += "ITEM: ATOMS radius z y x type id vx vy vz omegax omegay omegaz \n";
  for (const Atom& a : atoms) {
    s += fmt::format("{} {} {} {} {} {} {} {} {} {} {} {} \n", a.r, a.z, a.y, a.x, a.type, a.id, a.vx, a.vy, a.vz, a.wx,
                     a.wy, a.wz);
  }
  return s;
}

// Atom k at step s: values that encode (k, s) so a mix-up shows.
Atom Make(long id, int type, long step) {
  const double t = 1e-6 * step;
  return {id, type, 1e-3 * id + t, -1e-3 * id, 2e-4 * id, 0.1 * id, t, -0.1 * id, 1.0 * id, 2.0, -t, 0.001};
}

TEST(LiggghtsDump, ColumnsByNameAtomsSortedById) {
  const fs::path d = Dir("sort");
  std::ofstream(d / "a.dump") << DumpText(100, {Make(3, 1, 100), Make(1, 3, 100), Make(2, 4, 100)})
                              << DumpText(200, {Make(2, 4, 200), Make(3, 1, 200), Make(1, 3, 200)});
  const auto frames = ReadDumpFile(d / "a.dump");
  ASSERT_EQ(frames.size(), 2u);
  for (const DumpFrame& f : frames) {
    ASSERT_EQ(f.size(), 3u);
    for (std::size_t k = 0; k < 3; ++k) {
      const Atom a = Make(static_cast<long>(k + 1), 0, f.timestep);
      EXPECT_EQ(f.id[k], static_cast<long>(k + 1));
      EXPECT_DOUBLE_EQ(f.position[3 * k + 0], a.x);
      EXPECT_DOUBLE_EQ(f.position[3 * k + 1], a.y);
      EXPECT_DOUBLE_EQ(f.position[3 * k + 2], a.z);
      EXPECT_DOUBLE_EQ(f.velocity[3 * k + 1], a.vy);
      EXPECT_DOUBLE_EQ(f.angular_velocity[3 * k + 2], a.wz);
      EXPECT_DOUBLE_EQ(f.radius[k], 0.001);
    }
    EXPECT_EQ(f.type, (std::vector<int>{3, 4, 1}));
    EXPECT_DOUBLE_EQ(f.box[2][1], 0.02);
  }
  EXPECT_EQ(frames[1].timestep, 200);
  EXPECT_EQ(frames[1].line, 13);  // 9 header lines + 3 rows per frame
}

TEST(LiggghtsDump, OneFilePerFrameOrderedByTimestep) {
  const fs::path d = Dir("perframe");
  // Names sort lexically in the wrong order (dump.1000 < dump.500).
  for (long step : {500L, 1000L, 0L}) {
    std::ofstream(d / fmt::format("dump.{}.liggghts", step)) << DumpText(step, {Make(1, 1, step), Make(2, 1, step)});
  }
  const auto refs = IndexDumps({d / "dump.1000.liggghts", d / "dump.500.liggghts", d / "dump.0.liggghts"});
  ASSERT_EQ(refs.size(), 3u);
  EXPECT_EQ(refs[0].timestep, 0);
  EXPECT_EQ(refs[1].timestep, 500);
  EXPECT_EQ(refs[2].timestep, 1000);
  EXPECT_EQ(ReadDumpFrame(refs[2]).position[0], Make(1, 1, 1000).x);
}

std::string ErrorOf(const std::vector<fs::path>& files) {
  try {
    for (const auto& ref : IndexDumps(files)) ReadDumpFrame(ref);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(LiggghtsDump, MalformedInputNamesFileAndLine) {
  const fs::path d = Dir("bad");
  const std::string good = DumpText(10, {Make(1, 1, 10), Make(2, 1, 10)});
  {  // a non-number in row 2 (line 11)
    std::string s = good;
    s.replace(s.rfind("0.001"), 5, "abc");
    std::ofstream(d / "nan.dump") << s;
    const std::string e = ErrorOf({d / "nan.dump"});
    EXPECT_NE(e.find("nan.dump:11:"), std::string::npos) << e;
    EXPECT_NE(e.find("radius"), std::string::npos) << e;
  }
  {  // fewer rows than NUMBER OF ATOMS
    std::string s = good.substr(0, good.rfind("0.001"));
    std::ofstream(d / "short.dump") << s;
    const std::string e = ErrorOf({d / "short.dump"});
    EXPECT_NE(e.find("short.dump:11"), std::string::npos) << e;
  }
  {  // no id column
    std::string s = good;
    s.replace(s.find(" id "), 4, " ix ");
    std::ofstream(d / "noid.dump") << s;
    const std::string e = ErrorOf({d / "noid.dump"});
    EXPECT_NE(e.find("noid.dump:9:"), std::string::npos) << e;
    EXPECT_NE(e.find("'id'"), std::string::npos) << e;
  }
  {  // not a dump
    std::ofstream(d / "junk.dump") << "hello\n";
    EXPECT_NE(ErrorOf({d / "junk.dump"}).find("junk.dump:1: expected 'ITEM: TIMESTEP'"), std::string::npos);
  }
  {  // the same timestep in two files
    std::ofstream(d / "t1.dump") << good;
    std::ofstream(d / "t2.dump") << good;
    const std::string e = ErrorOf({d / "t1.dump", d / "t2.dump"});
    EXPECT_NE(e.find("timestep 10 appears twice"), std::string::npos) << e;
  }
  {  // bad atom count
    std::string s = good;
    s.replace(s.find("\n2\n"), 3, "\ntwo\n");
    std::ofstream(d / "count.dump") << s;
    EXPECT_NE(ErrorOf({d / "count.dump"}).find("count.dump:4: expected the number of atoms"), std::string::npos);
  }
}

TEST(LiggghtsImport, WritesH5mdWithSpeciesTimesAndNoWallAtoms) {
  const fs::path d = Dir("import");
  const double dt = 5e-6;
  for (long step : {2000L, 1000L}) {  // given out of order
    std::ofstream(d / fmt::format("dump.{}.liggghts", step))
        << DumpText(step, {Make(4, 4, step), Make(1, 1, step), Make(9, 2, step), Make(2, 3, step)});
  }
  std::ofstream(d / "scene.toml") << "# the scene\n";
  std::ofstream(d / "tumbler_export.json") << R"({"dt": 5e-6, "effects": ["friction", "rotation"]})";
  std::ofstream(d / "rotation_start.txt") << "600\n";
  LiggghtsImportOptions o;
  o.dumps = {d / "dump.2000.liggghts", d / "dump.1000.liggghts"};
  o.output = d / "run.h5";
  const LiggghtsImportSummary s = ImportLiggghts(o);
  EXPECT_EQ(s.frames, 2u);
  EXPECT_EQ(s.particles, 3u);
  EXPECT_DOUBLE_EQ(s.dt, dt);
  ASSERT_TRUE(s.rotation_start_step.has_value());
  EXPECT_EQ(*s.rotation_start_step, 600);

  const StoreReader r(d / "run.h5");
  EXPECT_EQ(r.meta().kind, FileKind::kSimulation);
  EXPECT_EQ(r.meta().source, "# the scene\n");
  EXPECT_EQ(r.meta().extra.at("engine"), "LIGGGHTS");
  EXPECT_EQ(r.meta().effects, (std::vector<std::string>{"friction", "rotation"}));
  ASSERT_EQ(r.frame_count(), 2u);
  EXPECT_EQ(r.particle_count(), 3u);
  EXPECT_EQ(r.steps(), (std::vector<std::int64_t>{1600, 2600}));  // settling steps + dump step
  EXPECT_EQ(r.meta().extra.at("rotation_start_step"), tumbler::MetaValue(600));
  EXPECT_DOUBLE_EQ(r.times()[1], 2000 * dt);
  const tumbler::Frame f = r.ReadFrame(1);
  EXPECT_EQ(f.species, (std::vector<std::int32_t>{0, 1, 2}));  // ids 1 (type 1), 2 (type 3), 4 (type 4)
  EXPECT_DOUBLE_EQ(f.position[3 * 2 + 0], Make(4, 4, 2000).x);
  EXPECT_DOUBLE_EQ(f.velocity[3 * 1 + 0], Make(2, 3, 2000).vx);
  EXPECT_DOUBLE_EQ(f.angular_velocity[3 * 0 + 2], Make(1, 1, 2000).wz);
  EXPECT_DOUBLE_EQ(f.diameter[0], 0.002);
}

TEST(LiggghtsImport, RefusesChangingAtomsAndLeavesNothing) {
  const fs::path d = Dir("changing");
  std::ofstream(d / "a.dump") << DumpText(1, {Make(1, 1, 1), Make(2, 1, 1)}) << DumpText(2, {Make(1, 1, 2)});
  LiggghtsImportOptions o;
  o.dumps = {d / "a.dump"};
  o.output = d / "run.h5";
  o.dt = 1e-5;
  try {
    ImportLiggghts(o);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.dump:12: timestep 2"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(d / "run.h5"));
  o.dt = 0.0;  // no tumbler_export.json here
  EXPECT_THROW(ImportLiggghts(o), InputError);
}

}  // namespace
}  // namespace tumbler::sim
