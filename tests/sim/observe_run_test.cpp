// Observers inside RunScene: only what [observe] asks for is built and written; /meta lists
// them; a checkpointed run interrupted and resumed writes the same observation tables, bit
// for bit, as an uninterrupted one.
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "tumbler/core/store.h"
#include "tumbler/sim/observer.h"
#include "tumbler/sim/run.h"
#include "tumbler/sim/scene_loader.h"

namespace tumbler::sim {
namespace {

namespace fs = std::filesystem;

std::string TinyScene(const std::string& observe, const std::string& output) {
  return "seed = 3\n[material]\ndensity = 1308.0\nfriction = 0.5\nrestitution = 0.87\ncollision_time = 1e-4\n"
         "[tumbler]\nshape = \"sphere\"\ndiameter = 0.02\nrpm = 30.0\nfill = 0.3\n"
         "[particles]\ndiameter = 0.002\ntracer_diameter = 0.003\n"
         "[fill]\nsettle_speed = 0.02\nsettle_max_time = 0.15\n"
         "[integration]\nsteps_per_collision = 10\nduration = 0.2\n" +
         observe + "[output]\nsnapshot_interval = 0.02\n" + output;
}

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

bool HasEffect(const std::vector<std::string>& e, const std::string& what) {
  for (const auto& s : e)
    if (s == what) return true;
  return false;
}

TEST(ObserveRun, NoObserveBuildsNothingAndWritesNoTable) {
  const Scene scene = ParseScene(TinyScene("", ""), "tiny.toml");
  ObserverContext ctx;
  ctx.tracer_ids = {0};
  const ObserverRequest req = ObserverRequest::FromScene(scene.observe, ctx);
  EXPECT_FALSE(req.any());
  EXPECT_TRUE(MakeObservers(req, ctx).empty());  // not even validated: nothing asked
  RunOptions opt;
  opt.output = Dir("observe_none") / "run.h5";
  const RunSummary s = RunScene(scene, opt);
  ASSERT_TRUE(s.completed);
  EXPECT_EQ(s.timing.observe, 0.0);
  const StoreReader rd(opt.output);
  EXPECT_TRUE(rd.table_names().empty());
  for (const auto& e : rd.meta().effects) EXPECT_EQ(e.find("observer"), std::string::npos) << e;
  EXPECT_EQ(rd.meta().extra.at("observers"), "");
}

TEST(ObserveRun, PassesResidenceReposeAskedBuildThoseThree) {
  const Scene scene =
      ParseScene(TinyScene("[observe]\npasses = true\nresidence = true\nrepose = true\n", ""), "tiny.toml");
  RunOptions opt;
  opt.output = Dir("observe_passes") / "run.h5";
  const RunSummary s = RunScene(scene, opt);
  ASSERT_TRUE(s.completed);
  EXPECT_GT(s.timing.observe, 0.0);
  EXPECT_TRUE(HasEffect(s.effects, "observer: passes"));
  EXPECT_TRUE(HasEffect(s.effects, "observer: residence"));
  EXPECT_TRUE(HasEffect(s.effects, "observer: free_surface"));
  const StoreReader rd(opt.output);
  EXPECT_TRUE(rd.has_table("passes"));
  EXPECT_TRUE(rd.has_table("residence"));
  ASSERT_TRUE(rd.has_table("free_surface"));
  EXPECT_FALSE(rd.has_table("band"));
  EXPECT_EQ(rd.meta().extra.at("observers"), "passes,residence,free_surface");
  // free surface sampled inline every T/20 = 0.1 s over 0.2 s: t = 0, 0.1, 0.2
  const ObservationTable fs_t = rd.ReadTable("free_surface");
  ASSERT_EQ(fs_t.rows(), 3u);
  EXPECT_NEAR(fs_t.Real("time")[2], 0.2, 1e-9);
  // the settled surface is near the geometry's level (+- a bead)
  EXPECT_NEAR(fs_t.Real("height")[0], s.predicted_level, 0.002);
  for (const std::string& m : s.warning_messages) EXPECT_EQ(m.find("not compute"), std::string::npos) << m;
}

// Several tracers: the residence observer follows each of them, inline and offline (`tumbler
// observe` reads the ids back from /meta tracer_ids).
TEST(ObserveRun, ResidenceFollowsEveryTracerInlineAndOffline) {
  std::string text = TinyScene("[observe]\nresidence = true\n", "");
  text.replace(text.find("tracer_diameter = 0.003\n"), 24, "tracer_diameter = 0.003\ntracers = 3\n");
  const Scene scene = ParseScene(text, "tiny.toml");
  RunOptions opt;
  opt.output = Dir("observe_tracers") / "run.h5";
  const RunSummary s = RunScene(scene, opt);
  ASSERT_TRUE(s.completed);
  const StoreReader rd(opt.output);
  const std::string ids = rd.meta().extra.at("tracer_ids").ToText();
  EXPECT_EQ(std::count(ids.begin(), ids.end(), ','), 2) << ids;
  ASSERT_TRUE(rd.has_table("residence"));
  EXPECT_EQ(rd.ReadTable("residence").attributes.at("tracer_ids"), ids);
  ObserveFileOptions o;
  o.input = opt.output;
  o.output = opt.output.parent_path() / "observed.h5";
  ObserverRequest req;
  req.residence = true;
  o.request = req;
  ObserveFile(o);
  const StoreReader offline(o.output);
  ASSERT_TRUE(offline.has_table("residence"));
  EXPECT_EQ(offline.ReadTable("residence").attributes.at("tracer_ids"), ids);
  // --tracer-id N: that bead alone
  o.tracer_id = std::stoi(ids.substr(ids.rfind(',') + 1));
  o.output = opt.output.parent_path() / "observed_one.h5";
  ObserveFile(o);
  EXPECT_EQ(StoreReader(o.output).ReadTable("residence").attributes.at("tracer_ids"), std::to_string(o.tracer_id));
}

TEST(ObserveRun, EveryObserverAskedWritesItsTables) {
  std::string text = TinyScene(
      "[observe]\nfield = { bin = 1.3, every = 100 }\nband_rotations = [0.05]\n"
      "sections = [0.0, 0.003]\n",
      "");
  text.replace(text.find("tracer_diameter = 0.003\n"), 24, "band = [-0.004, 0.002]\n");
  const Scene scene = ParseScene(text, "tiny.toml");
  RunOptions opt;
  opt.output = Dir("observe_all") / "run.h5";
  const RunSummary s = RunScene(scene, opt);
  ASSERT_TRUE(s.completed);
  const StoreReader rd(opt.output);
  EXPECT_FALSE(rd.has_table("passes"));        // not asked
  EXPECT_FALSE(rd.has_table("residence"));     // not asked (and no tracer)
  EXPECT_FALSE(rd.has_table("free_surface"));  // not asked
  ASSERT_TRUE(rd.has_table("field_grid"));
  EXPECT_TRUE(rd.has_array("/observations/field/velocity"));
  EXPECT_TRUE(rd.has_array("/observations/field/counts"));
  // every 100 steps at dt = 1e-5 s over 0.2 s: 200 samples + the start
  EXPECT_EQ(rd.ReadTable("field_grid").Integer("frames")[0], 201);
  EXPECT_TRUE(rd.has_table("trajectory_0"));
  ASSERT_TRUE(rd.has_table("band"));
  const ObservationTable band = rd.ReadTable("band");
  ASSERT_EQ(band.rows(), 1u);  // 0.05 rotations = 0.1 s: the frame nearest to it
  EXPECT_NEAR(band.Real("rotations")[0], 0.05, 0.01);
  ASSERT_TRUE(rd.has_table("section_band"));
  const ObservationTable sec = rd.ReadTable("section_band");
  EXPECT_GT(sec.rows(), 0u);
  for (double x : sec.Real("plane_x")) EXPECT_TRUE(x == 0.0 || x == 0.003) << x;
  EXPECT_EQ(rd.meta().extra.at("observers"), "field,band,sections");
}

bool SameTable(const ObservationTable& a, const ObservationTable& b) {
  if (a.columns.size() != b.columns.size() || a.rows() != b.rows()) return false;
  for (std::size_t c = 0; c < a.columns.size(); ++c) {
    const Column &x = a.columns[c], &y = b.columns[c];
    if (x.name != y.name || x.type != y.type) return false;
    if (x.real.size() != y.real.size() || x.integer != y.integer) return false;
    if (!x.real.empty() && std::memcmp(x.real.data(), y.real.data(), 8 * x.real.size()) != 0) return false;
  }
  return true;
}

TEST(ObserveRun, ResumedRunWritesTheSameObservationsBitwise) {
  const std::string text =
      TinyScene("[observe]\npasses = true\nresidence = true\nrepose = true\n", "checkpoint_interval = 0.05\n");
  const Scene scene = ParseScene(text, "tiny.toml");
  RunOptions a;
  a.output = Dir("observe_resume_a") / "run.h5";
  ASSERT_TRUE(RunScene(scene, a).completed);
  RunOptions b;
  b.output = Dir("observe_resume_b") / "run.h5";
  b.stop_after_checkpoints = 2;
  ASSERT_FALSE(RunScene(scene, b).completed);
  b.stop_after_checkpoints = -1;
  b.resume = true;
  const RunSummary sb = RunScene(scene, b);
  ASSERT_TRUE(sb.resumed);
  const StoreReader ra(a.output), rb(b.output);
  for (const char* t : {"passes", "residence", "free_surface"}) {
    ASSERT_TRUE(ra.has_table(t) && rb.has_table(t)) << t;
    EXPECT_TRUE(SameTable(ra.ReadTable(t), rb.ReadTable(t))) << t;
  }
  // checkpointed: computed from the snapshots (0.02 s apart), 11 of them over 0.2 s
  EXPECT_EQ(ra.ReadTable("free_surface").rows(), 3u);  // still every T/20 = 0.1 s
}

}  // namespace
}  // namespace tumbler::sim
