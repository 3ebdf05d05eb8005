// The committed paper-scale results (results/paper/, scripts/reproduce_paper.sh): every
// NAME.drift.json there (causes/ included) is what `tumbler drift --fold` said of NAME.h5 when it was written.
// The current statistics code (report::AnalyzeSide, core/stats.h) must say the same of the
// same passes: a change to the binning, the fit, the lack-of-fit test or the maximum that
// moves a reported number fails here. Hours of DEM are not rerun: the tables are committed.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tumbler/report/compare.h"

namespace tumbler::testing {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> DriftFiles() {
  std::vector<fs::path> out;
  const fs::path dir = fs::path(TUMBLER_SOURCE_DIR) / "results" / "paper";
  if (!fs::is_directory(dir)) return out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {  // causes/ too
    const std::string name = e.path().filename().string();
    if (name.size() > 11 && name.substr(name.size() - 11) == ".drift.json") out.push_back(e.path());
  }
  return out;
}

double Num(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

void ExpectSame(double committed, double now, const std::string& what) {
  if (std::isnan(committed)) {
    EXPECT_TRUE(std::isnan(now)) << what;
    return;
  }
  EXPECT_NEAR(now, committed, 1e-9 * std::max(1.0, std::abs(committed))) << what;
}

TEST(PaperResults, TheStatisticsStillGiveTheCommittedNumbers) {
  const std::vector<fs::path> files = DriftFiles();
  ASSERT_FALSE(files.empty()) << "results/paper/ holds no *.drift.json";
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.filename().string());
    std::ifstream in(p);
    const nlohmann::json j = nlohmann::json::parse(in);
    std::string h5 = p.string();
    h5 = h5.substr(0, h5.size() - 11) + ".h5";
    ASSERT_TRUE(fs::exists(h5)) << h5;
    report::CompareOptions o;
    o.fold = j.at("folded").get<bool>();
    o.bin_width_d = j.at("bin_width_d").get<double>();
    o.fit_degree = j.at("fit").at("degree").get<int>();
    if (j.contains("peak")) o.peak_replicas = j.at("peak").at("replicas").get<int>();
    const report::SideAnalysis s = report::AnalyzeSide(std::vector<fs::path>{h5}, "simulation", o);
    EXPECT_EQ(s.z_over_w.size(), j.at("passes").get<std::size_t>());
    const nlohmann::json& bins = j.at("bins");
    ASSERT_EQ(s.bins.size(), bins.size());
    for (std::size_t k = 0; k < s.bins.size(); ++k) {
      EXPECT_EQ(s.bins[k].n, bins[k].at("n").get<std::size_t>()) << k;
      ExpectSame(Num(bins[k].at("mean")), s.bins[k].mean, "bin mean " + std::to_string(k));
      ExpectSame(Num(bins[k].at("ci_half")), s.bins[k].ci_half, "bin CI " + std::to_string(k));
    }
    EXPECT_EQ(s.fit.ok, j.at("fit").at("ok").get<bool>());
    EXPECT_EQ(s.fit.accepted, j.at("fit").at("accepted").get<bool>());
    ExpectSame(Num(j.at("fit").at("p_value")), s.fit.p_value, "lack-of-fit p");
    EXPECT_EQ(s.master.ok, j.at("maximum").at("ok").get<bool>());
    ExpectSame(Num(j.at("maximum").at("z_over_w")), s.master.z_max_over_w, "z_max / w");
    ExpectSame(Num(j.at("maximum").at("dz_over_d")), s.master.dz_max_over_d, "dz_max / d");
    if (j.contains("peak")) {  // the poleward peak and its bootstrap interval (fixed seed: exact)
      const nlohmann::json& pk = j.at("peak");
      EXPECT_EQ(s.peak.found, pk.at("found").get<bool>());
      ExpectSame(Num(pk.at("z_over_w")), s.peak.z_over_w, "peak z / w");
      ExpectSame(Num(pk.at("dz_over_d")), s.peak.dz_over_d, "peak dz / d");
      ExpectSame(Num(pk.at("dz_interval")[0]), s.peak.dz_lo, "peak dz low");
      ExpectSame(Num(pk.at("dz_interval")[1]), s.peak.dz_hi, "peak dz high");
      EXPECT_EQ(s.peak.replicas_with_peak, pk.at("replicas_with_peak").get<int>());
    }
  }
}

}  // namespace
}  // namespace tumbler::testing
