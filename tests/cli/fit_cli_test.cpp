// `tumbler fit` end to end: NIST Gauss1 converted to two columns, the JSON contract, bad input.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli/run_cli.h"

namespace {

using tumbler::testing::LineCount;
using tumbler::testing::RunCli;

const std::filesystem::path kTmp = TUMBLER_TEST_TMP;

struct Nist {
  std::vector<double> x, y, cert;
  double rss = 0;
};

// NIST StRD file: "bK = start1 start2 certified sd" lines, RSS line, data (y then x).
Nist ReadGauss1() {
  Nist n;
  std::ifstream f(std::string(TUMBLER_SOURCE_DIR) + "/tests/data/nist/Gauss1.dat");
  std::string line;
  bool data = false;
  n.cert.assign(8, NAN);
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    if (data) {
      double yv, xv;
      if (ss >> yv >> xv) {
        n.x.push_back(xv);
        n.y.push_back(yv);
      }
      continue;
    }
    if (line.find("Data:") != std::string::npos && line.find(" y ") != std::string::npos) {
      data = true;
      continue;
    }
    std::string b, eq;
    double s1, s2, c;
    if (ss >> b >> eq >> s1 >> s2 >> c && b.size() == 2 && b[0] == 'b' && eq == "=") n.cert[b[1] - '1'] = c;
    const std::string key = "Residual Sum of Squares:";
    if (line.find(key) != std::string::npos) n.rss = std::stod(line.substr(line.find(key) + key.size()));
  }
  return n;
}

TEST(FitCli, Gauss1TwoColumnsJsonContract) {
  const Nist n = ReadGauss1();
  ASSERT_EQ(n.x.size(), 250u);
  const auto path = kTmp / "gauss1_xy.txt";
  {
    std::ofstream f(path);
    f << "# NIST Gauss1 as x y\n";
    f.precision(17);
    for (size_t i = 0; i < n.x.size(); ++i) f << n.x[i] << " " << n.y[i] << "\n";
  }
  const auto r = RunCli("fit '" + path.string() + "' --peaks 2 --baseline exponential --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"converged", "rss", "iterations", "baseline", "peaks"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_GT(j["iterations"].get<int>(), 0);
  EXPECT_NEAR(j["rss"].get<double>(), n.rss, 1e-6 * n.rss);
  EXPECT_NEAR(j["baseline"]["scale"].get<double>(), n.cert[0], 1e-6 * n.cert[0]);
  EXPECT_NEAR(j["baseline"]["rate"].get<double>(), n.cert[1], 1e-6 * n.cert[1]);
  ASSERT_EQ(j["peaks"].size(), 2u);
  for (int k = 0; k < 2; ++k) {
    const auto& p = j["peaks"][k];
    for (const char* key : {"amplitude", "center", "sigma", "amplitude_err", "center_err", "sigma_err"})
      EXPECT_TRUE(p.contains(key) && p[key].is_number()) << key;
    EXPECT_NEAR(p["amplitude"].get<double>(), n.cert[2 + 3 * k], 1e-6 * n.cert[2 + 3 * k]);
    EXPECT_NEAR(p["center"].get<double>(), n.cert[3 + 3 * k], 1e-6 * n.cert[3 + 3 * k]);
    EXPECT_NEAR(p["sigma"].get<double>(), n.cert[4 + 3 * k] / std::sqrt(2.0), 1e-6 * n.cert[4 + 3 * k]);
  }
}

TEST(FitCli, ConstantBaselineKeyAndStart) {
  const auto path = kTmp / "one_peak.txt";
  {
    std::ofstream f(path);
    f.precision(17);
    for (int i = 0; i < 60; ++i) {
      const double u = (i - 31.5) / 4.0;
      f << i << "\t" << 2.0 + 7.0 * std::exp(-0.5 * u * u) << "  # sample " << i << "\n";
    }
  }
  const auto r = RunCli("fit '" + path.string() + "' --baseline constant --start 1,5,30,3 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_NEAR(j["baseline"]["c"].get<double>(), 2.0, 1e-6);
  EXPECT_NEAR(j["peaks"][0]["center"].get<double>(), 31.5, 1e-6);
  EXPECT_NEAR(j["peaks"][0]["sigma"].get<double>(), 4.0, 1e-6);
}

TEST(FitCli, NanOnLine7IsAnInputError) {
  const auto path = kTmp / "with_nan.txt";
  {
    std::ofstream f(path);
    f << "# x y\n";                                                // line 1
    for (int i = 0; i < 5; ++i) f << i << " " << 1.0 + i << "\n";  // lines 2-6
    f << "5 nan\n";                                                // line 7
    for (int i = 6; i < 20; ++i) f << i << " 1.0\n";
  }
  const auto r = RunCli("fit '" + path.string() + "' --peaks 1 --baseline constant --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("with_nan.txt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":7"), std::string::npos) << r.err;
  EXPECT_NE(r.out.find("\"exit_code\":2"), std::string::npos) << r.out;  // --json: the error as JSON
}

TEST(FitCli, MalformedLineIsAnInputError) {
  const auto path = kTmp / "malformed.txt";
  {
    std::ofstream f(path);
    f << "0 1\n1 2\n2 three\n";
  }
  const auto r = RunCli("fit '" + path.string() + "' --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("malformed.txt:3"), std::string::npos) << r.err;
}

TEST(FitCli, TooFewPointsIsAnInputError) {
  const auto path = kTmp / "too_few.txt";
  {
    std::ofstream f(path);
    f << "0 1\n1 5\n2 1\n";
  }
  const auto r = RunCli("fit '" + path.string() + "' --peaks 2 --baseline linear --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(LineCount(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("too_few.txt"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("parameters"), std::string::npos) << r.err;
}

TEST(FitCli, BadBaselineNamesTheOption) {
  const auto path = kTmp / "one_peak.txt";
  const auto r = RunCli("fit '" + path.string() + "' --baseline cubic");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--baseline"), std::string::npos) << r.err;
}

}  // namespace
