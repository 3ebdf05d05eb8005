// `tumbler fit-material` end to end. The twin: a synthetic experiment made by `tumbler sim` of the
// test scene at friction 0.45 (another seed than any run of the fit), fitted back over
// friction 0.2 ... 1.0 from its angle of repose; the interval must hold the truth and be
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
}

TEST(FitMaterialCli, RefusesARangeOutsideTheMaterialsValidRange) {
  const fs::path d = Dir("fit_material_range");
  const fs::path exp = ShortExperiment(d, "0.03", true);
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary restitution=0.4:1.2", "outside the valid range");
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary density=1000:2000", "not a material key");
}

TEST(FitMaterialCli, RefusesASceneOfAnotherTumbler) {
  const fs::path d = Dir("fit_material_other");
  const fs::path exp = ShortExperiment(d, "0.024", true);
  ExpectRefused(d, Q(exp) + " --scene " + Q(kScene) + " --vary friction=0.2:1.0", "is not the scene's");
}

TEST(FitMaterialCli, TwinRecoversTheFrictionOfASyntheticExperiment) {
  const fs::path d = Dir("fit_material_twin");
  const fs::path truth = SceneWith(d, "truth.toml", {{"friction", "0.45"}, {"seed", "1234"}});
  const auto sim = RunCli("sim " + Q(truth) + " -o " + Q(d / "exp.h5") + " -q --threads 2");
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  const std::string fit = "fit-material " + Q(d / "exp.h5") + " --scene " + Q(kScene) +
                          " --vary friction=0.2:1.0 --levels 5 --threads 2 -o " + Q(d / "fit.json") + " --report " +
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
  EXPECT_EQ(j["observables"].size(), 1u);  // the scene observes the repose angle only
  EXPECT_EQ(nlohmann::json::parse(Slurp(d / "fit.json")), j);
  EXPECT_NE(Slurp(d / "fit.html").find("<svg"), std::string::npos);

  // A refit costs no new run, and gives the same numbers.
  fs::remove(d / "fit.json");
  const auto again = RunCli(fit);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json j2 = nlohmann::json::parse(again.out);
  for (const auto& ev : j2["evaluations"]) EXPECT_TRUE(ev["cached"].get<bool>());
  EXPECT_EQ(j2["parameters"], j["parameters"]);
}

}  // namespace
