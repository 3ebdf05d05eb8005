// `tumbler fit-material` end to end. The twin: a synthetic experiment made by `tumbler sim` of the
// test scene (with a band and a section) at friction 0.45 (another seed than any run of the fit), fitted back over
// friction 0.2 ... 1.0 from its angle of repose and the section's band edges; the interval must hold the truth and be
// informative; a second fit reuses every cached run. Bad input: one line, exit 2, nothing written.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"

namespace {

namespace fs = std::filesystem;
using tumbler::testing::LineCount;
using tumbler::testing::RunCli;
using tumbler::testing::Slurp;

const fs::path kScene = fs::path(TUMBLER_SOURCE_DIR) / "tests/data/fit_material_scene.toml";

fs::path Dir(const std::string& name) {
  const fs::path d = fs::path(TUMBLER_TEST_TMP) / name;
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// The test scene with other values: each `key = ...` line (key: a regex) gets the new value.
fs::path SceneWith(const fs::path& d, const std::string& name,
                   const std::vector<std::pair<std::string, std::string>>& lines) {
  std::string text = Slurp(kScene);
  for (const auto& [key, value] : lines)
    text = std::regex_replace(text, std::regex("(^|\n)(" + key + ") = [^\n]*"), "$1$2 = " + value);
  const fs::path p = d / name;
  std::ofstream(p) << text;
  return p;
}

int FileCount(const fs::path& d) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(d)) n += e.is_regular_file() || e.is_directory();
  return n;
}

// A short run of a tumbler scene as the experiment (0.3 s: a few free-surface frames).
fs::path ShortExperiment(const fs::path& d, const std::string& diameter, bool repose) {
  const fs::path s =
      SceneWith(d, "exp_scene.toml",
                {{"diameter(?= = 0\\.03\n)", diameter}, {"rotations", "0.3"}, {"repose", repose ? "true" : "false"}});
  const auto r = RunCli("sim " + Q(s) + " -o " + Q(d / "exp.h5") + " -q");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  fs::remove(s);
  return d / "exp.h5";
}

void ExpectRefused(const fs::path& d, const std::string& args, const std::string& message) {
  const int before = FileCount(d);
  const auto r = RunCli("fit-material " + args + " -o " + Q(d / "fit.json") + " --report " + Q(d / "fit.html"));
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
  EXPECT_EQ(FileCount(d), before) << "something was written";
  EXPECT_FALSE(fs::exists(d / "fit.json"));
  EXPECT_FALSE(fs::exists(d / "fit.runs"));
}

TEST(FitMaterialCli, RefusesAnExperimentWithoutObservables) {
  const fs::path d = Dir("fit_material_none");
  const fs::path exp = ShortExperiment(d, "0.03", false);
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0", "none of the observables");
  // an angle of repose but no passes: nothing for --observables wall_cycle
  const fs::path angle = ShortExperiment(d, "0.03", true);
  ExpectRefused(d, Q(angle) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0 --observables wall_cycle",
                "none of the observables a material fit uses among --observables");
}

TEST(FitMaterialCli, RefusesARangeOutsideTheMaterialsValidRange) {
  const fs::path d = Dir("fit_material_range");
  const fs::path exp = ShortExperiment(d, "0.03", true);
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary restitution=0.4:1.2", "outside the valid range");
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary density=1000:2000", "not a material key");
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0 --method cma-es", "--method");
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0 --runs 7", "a search's budget");
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0 --method bobyqa --runs 2",
                "--runs: expected 3..1000");
}

TEST(FitMaterialCli, RefusesASceneOfAnotherTumbler) {
  const fs::path d = Dir("fit_material_other");
  const fs::path exp = ShortExperiment(d, "0.024", true);
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0", "is not the scene's");
}

TEST(FitMaterialCli, TwinRecoversTheFrictionOfASyntheticExperiment) {
  const fs::path d = Dir("fit_material_twin");
  // The test scene with a band and a section at x = 0: the band's edges in the section are
  // observables too (they come without a standard error: the runs' scatter weighs them).
  const fs::path scene =
      SceneWith(d, "scene.toml",
                {{"repose", "true\nsections = [0.0]"}, {"diameter(?= = 0\\.002)", "0.002\nband = [-0.004, 0.004]"}});
  const fs::path truth = d / "truth.toml";
  {  // the truth is the scene above at friction 0.45
    std::string text = Slurp(scene);
    text = std::regex_replace(text, std::regex("\nfriction = [^\n]*"), "\nfriction = 0.45");
    text = std::regex_replace(text, std::regex("(^|\n)seed = [^\n]*"), "$1seed = 1234");
    std::ofstream(truth) << text;
  }
  const auto sim = RunCli("sim " + Q(truth) + " -o " + Q(d / "exp.h5") + " -q --threads 1");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string fit = "fit-material " + Q(d / "exp.h5") + " --scene " + Q(scene) +
                          " --vary friction=0.2:1.0 --levels 5 --threads 1 -o " + Q(d / "fit.json") + " --report " +
                          Q(d / "fit.html") + " --json";
  const auto r = RunCli(fit);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& mu = j["parameters"]["friction"];
  ASSERT_TRUE(mu["identifiable"].get<bool>()) << mu.dump();
  const double lo = mu["interval"][0], hi = mu["interval"][1], value = mu["value"];
  std::printf("twin: friction %.3f, 95 %% interval [%.3f, %.3f] (truth 0.45)\n", value, lo, hi);
  EXPECT_LE(lo, 0.45);
  EXPECT_GE(hi, 0.45);
  EXPECT_LT(hi - lo, 0.4) << "not informative over a range of 0.8";
  ASSERT_EQ(j["evaluations"].size(), 5u);
  for (const auto& ev : j["evaluations"]) EXPECT_FALSE(ev["cached"].get<bool>());
  // The repose angle, the surface speed (both from the free-surface observer) and the section's
  // band edges every d of depth.
  int sections = 0, repose = 0, speed = 0;
  for (const auto& o : j["observables"]) {
    sections += o["family"] == "sections";
    repose += o["family"] == "repose";
    speed += o["family"] == "surface_speed";
    EXPECT_GT(o["uncertainty"].get<double>(), 0.0) << o.dump();
  }
  EXPECT_EQ(repose, 1);
  EXPECT_EQ(speed, 1);
  EXPECT_GE(sections, 4);
  EXPECT_EQ(j["observables"].size(), static_cast<std::size_t>(sections + repose + speed));
  EXPECT_EQ(nlohmann::json::parse(Slurp(d / "fit.json")), j);
  EXPECT_NE(Slurp(d / "fit.html").find("<svg"), std::string::npos);

  // A refit costs no new run, and gives the same numbers.
  fs::remove(d / "fit.json");
  const auto again = RunCli(fit);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json j2 = nlohmann::json::parse(again.out);
  for (const auto& ev : j2["evaluations"]) EXPECT_TRUE(ev["cached"].get<bool>());
  EXPECT_EQ(j2["parameters"], j["parameters"]);

  // NLopt's BOBYQA choosing the runs (its first three, the centre and +-0.5 of the half range, are
  // points of the factorial above: from the cache), the same estimator on them.
  const auto bobyqa = RunCli("fit-material " + Q(d / "exp.h5") + " --scene " + Q(scene) +
                             " --vary friction=0.2:1.0 --method bobyqa --runs 5 --threads 1 --cache " +
                             Q(d / "fit.runs") + " -o " + Q(d / "bobyqa.json") + " --json -q");
  ASSERT_EQ(bobyqa.exit_code, 0) << bobyqa.err;
  const nlohmann::json b = nlohmann::json::parse(bobyqa.out);
  EXPECT_EQ(b["design"], "bobyqa");
  EXPECT_EQ(j["design"], "factorial");
  ASSERT_LE(b["evaluations"].size(), 5u);
  EXPECT_TRUE(b["evaluations"][0]["cached"].get<bool>());
  const double best = b["search"]["best"]["friction"];
  std::printf("bobyqa: lowest-misfit run at friction %.3f (truth 0.45), %zu runs\n", best, b["evaluations"].size());
  EXPECT_NEAR(best, 0.45, 0.2);
  EXPECT_NE(b["method"].get<std::string>().find("BOBYQA"), std::string::npos);
}

// The twin through the cameras: the experiment's angle of repose is measured by `tumbler repose`
// on end-on pictures rendered from a run at friction 0.45; the fit pictures each of its runs
// the same way (an end-on silhouette reads ~1.4 deg steeper than the simulation's plane fit on
// this scene, which would bias the friction by ~0.05 if the two were compared).
TEST(FitMaterialCli, RenderedTwinThroughEndViewsAndRepose) {
  const fs::path d = Dir("fit_material_rendered");
  const fs::path truth = SceneWith(d, "truth.toml", {{"friction", "0.45"}, {"seed", "4321"}});
  ASSERT_EQ(RunCli("sim " + Q(truth) + " -o " + Q(d / "run.h5") + " -q --threads 1").exit_code, 0);
  fs::create_directories(d / "photos");
  const auto render = RunCli("render " + Q(d / "run.h5") + " --view end --frames 10: --width 320 --height 320 -o " +
                             Q(d / "photos/end_%03d.png") + " -q");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const auto repose = RunCli("repose " + Q(d) +
                             "/photos/end_*.png --diameter 0.03 --fill 0.3 --rpm 40 "
                             "--particle-diameter 0.002 --interval 0.03 -o " +
                             Q(d / "repose.h5") + " --json -q");
  ASSERT_EQ(repose.exit_code, 0) << repose.err;
  EXPECT_GT(nlohmann::json::parse(repose.out)["measured"].get<int>(), 60);
  const auto r = RunCli("fit-material " + Q(d / "repose.h5") + " --scene " + Q(kScene) +
                        " --vary friction=0.2:1.0 --levels 5 --threads 1 -o " + Q(d / "fit.json") + " --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  const nlohmann::json& mu = j["parameters"]["friction"];
  ASSERT_TRUE(mu["identifiable"].get<bool>()) << mu.dump();
  const double lo = mu["interval"][0], hi = mu["interval"][1];
  std::printf("rendered twin: friction %.3f, 95 %% interval [%.3f, %.3f] (truth 0.45)\n", mu["value"].get<double>(), lo,
              hi);
  EXPECT_LE(lo, 0.45);
  EXPECT_GE(hi, 0.45);
  EXPECT_LT(hi - lo, 0.4);
  for (const auto& ev : j["evaluations"])
    EXPECT_TRUE(fs::exists(fs::path(ev["run"].get<std::string>()).replace_extension(".end_repose.h5")));

  // A refit from the cache pictures nothing again and gives the same numbers.
  const auto again = RunCli("fit-material " + Q(d / "repose.h5") + " --scene " + Q(kScene) +
                            " --vary friction=0.2:1.0 --levels 5 --threads 1 --cache " + Q(d / "fit.runs") + " -o " +
                            Q(d / "fit2.json") + " --json -q");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json j2 = nlohmann::json::parse(again.out);
  for (const auto& ev : j2["evaluations"]) EXPECT_TRUE(ev["cached"].get<bool>());
  EXPECT_EQ(j2["parameters"], j["parameters"]);
  EXPECT_EQ(j2["observables"].size(), 1u);
}

// The wall cycle (core/cycle.h WallCycleFromPasses) as an observable: a synthetic experiment at
// friction 0.55 whose passes table is all the fit sees (--observables wall_cycle). The cycle
// shortens as friction rises (on this scene ~1.08 T at mu = 0.4, 0.88 at 0.6, 0.79 at 0.8), so
// it alone fixes friction; both sides' intervals are counted with the experiment's cycle.
TEST(FitMaterialCli, WallCycleFromThePassesAloneRecoversTheFriction) {
  const fs::path d = Dir("fit_material_wall_cycle");
  const fs::path scene = SceneWith(d, "scene.toml", {{"repose", "true\npasses = true"}, {"rotations", "2.5"}});
  const fs::path truth = d / "truth.toml";
  {
    std::string text = Slurp(scene);
    text = std::regex_replace(text, std::regex("\nfriction = [^\n]*"), "\nfriction = 0.55");
    text = std::regex_replace(text, std::regex("(^|\n)seed = [^\n]*"), "$1seed = 1234");
    std::ofstream(truth) << text;
  }
  ASSERT_EQ(RunCli("sim " + Q(truth) + " -o " + Q(d / "exp.h5") + " -q --threads 1").exit_code, 0);
  const auto r = RunCli("fit-material " + Q(d / "exp.h5") + " --scene " + Q(scene) +
                        " --vary friction=0.3:0.9 --levels 4 --threads 1 --observables wall_cycle -o " +
                        Q(d / "fit.json") + " --json -q");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["observables"].size(), 1u);
  const nlohmann::json& o = j["observables"][0];
  EXPECT_EQ(o["family"], "wall_cycle");
  EXPECT_EQ(o["unit"], "T");
  const double cycle = o["experiment"], se = o["experiment_se"];
  std::printf("experiment's wall cycle %.3f +- %.3f T\n", cycle, se);
  EXPECT_GT(cycle, 0.6);
  EXPECT_LT(cycle, 1.3);
  EXPECT_GT(se, 0.0);
  EXPECT_LT(se, 0.05);
  const nlohmann::json& mu = j["parameters"]["friction"];
  ASSERT_TRUE(mu["identifiable"].get<bool>()) << mu.dump();
  const double lo = mu["interval"][0], hi = mu["interval"][1];
  std::printf("wall-cycle twin: friction %.3f, 95 %% interval [%.3f, %.3f] (truth 0.55)\n", mu["value"].get<double>(),
              lo, hi);
  EXPECT_LE(lo, 0.55);
  EXPECT_GE(hi, 0.55);
  EXPECT_LT(hi - lo, 0.4) << "not informative over a range of 0.6";
  for (const auto& ev : j["evaluations"]) {
    const double c = ev["simulated"]["wall cycle"];
    EXPECT_GT(c, 0.6) << ev.dump();  // counted with the experiment's cycle: never half or twice it
    EXPECT_LT(c, 1.3) << ev.dump();
  }
}

}  // namespace
