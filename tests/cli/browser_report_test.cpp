// The compare report in a real browser: headless Chromium (Debian's `chromium`) loads
// report.html from disk with networking off, every <img> decodes (naturalWidth > 0, read back
// from the data attributes the page's inline script sets, via --dump-dom), no console message
// at all, and a full-page screenshot whose figure areas are not blank (non-uniform pixels).
// Negative controls prove each check can fail.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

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

const char* const kChromium = "/usr/bin/chromium";
const char* const kPython = "/usr/bin/python3";

fs::path Dir(const std::string& name) {
  const fs::path dir = fs::path(TUMBLER_TEST_TMP) / ("browser_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

struct Browser {
  int exit_code = -1;
  std::string out, err;
};

// One headless Chromium run on a local file; `mode` is "--dump-dom" or "--screenshot=PATH".
Browser RunChromium(const fs::path& page, const std::string& mode, const fs::path& work, int height = 3000) {
  const fs::path profile = work / "profile";
  fs::remove_all(profile);
  fs::create_directories(profile);
  const fs::path out = work / "chromium.out", err = work / "chromium.err";
  const std::string cmd = std::string("timeout 120 ") + kChromium +
                          " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
                          " --disable-background-networking --disable-component-update --disable-sync"
                          " --disable-extensions --hide-scrollbars --force-device-scale-factor=1"
                          " --enable-logging=stderr --v=0 --user-data-dir=" +
                          Q(profile) + " --window-size=1200," + std::to_string(height) + " " + mode + " " +
                          Q("file://" + fs::absolute(page).string()) + " >" + Q(out) + " 2>" + Q(err);
  const int status = std::system(cmd.c_str());
  Browser b;
  b.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  b.out = Slurp(out);
  b.err = Slurp(err);
  return b;
}

std::string Attr(const std::string& dom, const std::string& name) {
  std::smatch m;
  const std::regex re("<body[^>]*\\s" + name + "=\"([^\"]*)\"");
  return std::regex_search(dom, m, re) ? m[1].str() : std::string();
}

std::string Unescape(std::string s) {
  for (auto [from, to] : {std::pair<const char*, const char*>{"&quot;", "\""}, {"&amp;", "&"}}) {
    for (std::size_t p = s.find(from); p != std::string::npos; p = s.find(from, p + 1)) {
      s.replace(p, std::strlen(from), to);
    }
  }
  return s;
}

// Console lines Chromium logs for the page (console.*, uncaught exceptions, failed loads).
std::vector<std::string> ConsoleLines(const std::string& err) {
  std::vector<std::string> lines;
  std::stringstream ss(err);
  std::string line;
  while (std::getline(ss, line)) {
    if (line.find(":CONSOLE") != std::string::npos || line.find("Uncaught") != std::string::npos) {
      lines.push_back(line);
    }
  }
  return lines;
}

// Per rectangle [x, y, w, h] of the screenshot: pixel standard deviation and the fraction of
// pixels that differ from the rectangle's most common colour (with Debian's numpy/matplotlib).
nlohmann::json PixelStats(const fs::path& png, const nlohmann::json& rects, const fs::path& work) {
  const fs::path script = work / "pixels.py", result = work / "pixels.json";
  std::ofstream(script) << R"py(
import json, sys
import numpy as np
import matplotlib.image as mpimg
img = mpimg.imread(sys.argv[1])[..., :3]
rects = json.loads(sys.argv[2])
out = []
for x, y, w, h in rects:
    crop = img[y:y + h, x:x + w].reshape(-1, 3)
    if crop.size == 0:
        out.append({"std": 0.0, "varied": 0.0, "pixels": 0}); continue
    q = np.round(crop * 255).astype(int)
    keys = q[:, 0] * 65536 + q[:, 1] * 256 + q[:, 2]
    vals, counts = np.unique(keys, return_counts=True)
    out.append({"std": float(crop.std()), "varied": float(1.0 - counts.max() / keys.size),
                "pixels": int(keys.size)})
json.dump({"height": img.shape[0], "width": img.shape[1], "rects": out}, open(sys.argv[3], "w"))
)py";
  const std::string cmd =
      std::string(kPython) + " " + Q(script) + " " + Q(png) + " " + Q(rects.dump()) + " " + Q(result);
  if (std::system(cmd.c_str()) != 0) return nlohmann::json();
  return nlohmann::json::parse(Slurp(result));
}

class BrowserReport : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kChromium)) << kChromium << " missing: scripts/setup.sh installs the "
                                       << "Debian package chromium";
  }
};

TEST_F(BrowserReport, LoadsEveryFigureWithoutConsoleErrorsAndNonBlankScreenshot) {
  const fs::path dir = Dir("report");
  // Section "photo" and "render" for Fig. 2, drawn with matplotlib.
  const std::string make_images =
      std::string(kPython) +
      " -c \"import numpy as np, matplotlib;"
      "matplotlib.use('Agg'); import matplotlib.pyplot as plt;"
      "y, x = np.mgrid[0:120, 0:160]; r = np.hypot(x - 80, y - 40);"
      "img = np.where(r < 70, np.where((x > 30) & (x < 70 + 10 * np.exp(-y / 20)), 0.9, 0.25), 0.6);"
      "plt.imsave('" +
      (dir / "photo.png").string() +
      "', img, cmap='gray');"
      "plt.imsave('" +
      (dir / "render.png").string() + "', img[:, ::-1], cmap='copper')\"";
  ASSERT_EQ(std::system(make_images.c_str()), 0);
  WritePaperLikePair(dir / "EXP.h5", dir / "SIM.h5", "photo.png", "render.png");
  std::ofstream(dir / "bench.json") << R"({"rows": [{"name": "centroid", "time_s": 1e-5, "rms_px": 0.3},
                      {"name": "gauss fit", "time_s": 2e-4, "rms_px": 0.04}]})";
  // This pair has residence tables: the residence figure (with Table II) is drawn too.
  const CliResult r = RunCli("compare " + Q(dir / "EXP.h5") + " " + Q(dir / "SIM.h5") + " -o " +
                             Q(dir / "report.html") + " --bench " + Q(dir / "bench.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  const std::string html = Slurp(dir / "report.html");
  int imgs = 0;
  for (std::size_t p = html.find("<img "); p != std::string::npos; p = html.find("<img ", p + 1)) ++imgs;
  // drift, master, band, section images, section band, residence, one knob.
  ASSERT_EQ(imgs, 7) << summary.dump(1);

  // 1. DOM after load: every image decoded; no console line at all.
  const Browser dom = RunChromium(dir / "report.html", "--dump-dom", dir);
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_EQ(Attr(dom.out, "data-images"), "loaded") << dom.out.substr(0, 2000);
  EXPECT_EQ(Attr(dom.out, "data-image-count"), std::to_string(imgs));
  EXPECT_THAT(ConsoleLines(dom.err), ::testing::IsEmpty());
  const int height = std::atoi(Attr(dom.out, "data-doc-height").c_str());
  ASSERT_GT(height, 1000);
  const auto rects = nlohmann::json::parse(Unescape(Attr(dom.out, "data-figure-rects")));
  ASSERT_EQ(rects.size(), static_cast<std::size_t>(imgs));

  // 2. Full-page screenshot: every figure area has structure (not one flat colour).
  const fs::path shot = fs::path(TUMBLER_TEST_TMP) / "browser_report_screenshot.png";
  fs::remove(shot);
  const Browser sc = RunChromium(dir / "report.html", "--screenshot=" + shot.string(), dir, std::min(height, 16000));
  ASSERT_EQ(sc.exit_code, 0) << sc.err;
  ASSERT_TRUE(fs::exists(shot));
  EXPECT_THAT(ConsoleLines(sc.err), ::testing::IsEmpty());
  const auto px = PixelStats(shot, rects, dir);
  ASSERT_TRUE(px.is_object());
  EXPECT_EQ(px["width"], 1200);
  for (std::size_t i = 0; i < rects.size(); ++i) {
    const auto& s = px["rects"][i];
    EXPECT_GT(s["pixels"].get<int>(), 100 * 100) << "figure " << i << " too small: " << rects[i];
    EXPECT_GT(s["std"].get<double>(), 0.02) << "figure " << i << " looks blank";
    EXPECT_GT(s["varied"].get<double>(), 0.01) << "figure " << i << " looks blank";
  }
}

// A knob file of one knob whose labels would collide if printed at their points: five values
// with nearly the same time and error.
std::string KnobFile(const std::string& benchmark, const std::string& key) {
  return R"({"format": "tumbler-knobs", "version": 1, "benchmark": ")" + benchmark +
         R"(", "context": "machine: test; size: tiny", "knobs": [{"key": ")" + key +
         R"(", "name": "a knob", "unit": "px",
     "time": {"label": "CPU time per frame", "unit": "s"},
     "metrics": [{"key": "rms", "label": "RMS error", "unit": "px"},
                 {"key": "beta", "label": "angle", "unit": "deg", "kind": "value"}],
     "rows": [{"value": "3 px", "time": 1.00e-3, "metrics": {"rms": 0.300, "beta": 24.0}, "ci": {"beta": 0.5}},
              {"value": "4 px", "time": 1.01e-3, "metrics": {"rms": 0.301, "beta": 24.1}, "ci": {"beta": 0.5}},
              {"value": "6 px", "time": 1.02e-3, "metrics": {"rms": 0.302, "beta": 24.2}, "default": true},
              {"value": "8 px", "time": 1.03e-3, "metrics": {"rms": 0.303, "beta": 24.3}},
              {"value": "12 px", "time": 3.0e-2, "metrics": {"rms": 0.05, "beta": null}},
              {"value": "one engine step", "time": 1e-4, "reference": true, "metrics": {}}]}]})";
}

// The report a researcher would send: a seed replica, two knob files, the paper's conditions
// (D = 14 cm, f = 50 %, 10 rpm, d = 2 mm, the paper's Fig. 8a), inputs inside and outside the
// report's folder given by absolute paths. The page has one figure per knob file, the seed
// spread and the paper series, names every input relative to its folder or by file name, and
// still works after the folder is moved.
TEST_F(BrowserReport, SeedSpreadPaperSeriesOneFigurePerKnobAndRelativePathsOnly) {
  const fs::path root = fs::absolute(Dir("sendable"));
  const fs::path rep = root / "report", in = rep / "in", out = root / "elsewhere";
  fs::create_directories(in);
  fs::create_directories(out);
  WritePaperLikePair(in / "EXP.h5", in / "SIM.h5");
  {
    // The replica: the simulation's tables with other band centres (another seed) and a free
    // surface on both runs.
    std::vector<double> z, dz, t, a1, a2;
    DriftSample(20000, 0.98, 1.1, 3.0, 0.07, 0.002, 12, &z, &dz);
    for (int k = 0; k <= 40; ++k) {
      t.push_back(0.3 * k);
      a1.push_back((24.0 + 0.3 * std::sin(k)) * 3.14159265358979 / 180);
      a2.push_back((24.6 + 0.3 * std::cos(k)) * 3.14159265358979 / 180);
    }
    FileMeta m = SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10.0);
    m.extra["seed"] = "12";
    WriteStore(out / "REP.h5", m,
               {PassesTable(z, dz),
                BandTable({0, 4, 10, 25}, {-0.0309, -0.0392, -0.0318, -0.0236}, {0.0008, 0.001, 0.0011, 0.0012}),
                FreeSurfaceTable(t, a2)});
    FileMeta ms = SphereMeta(FileKind::kSimulation, 0.14, 0.5, 0.002, 10.0);
    ms.extra["seed"] = "11";
    WriteStore(in / "SIMFS.h5", ms, {FreeSurfaceTable(t, a1)});
  }
  fs::create_directories(in / "bench");
  std::ofstream(in / "bench" / "track.json") << KnobFile("track_accuracy", "half_window");
  std::ofstream(out / "dem.json") << KnobFile("dem_timestep", "dt");
  const CliResult r =
      RunCli("compare " + Q(in / "EXP.h5") + " " + Q(in / "SIM.h5") + " --sim-file " + Q(in / "SIMFS.h5") +
             " --sim-replica " + Q(out / "REP.h5") + " -o " + Q(rep / "report.html") + " --bench " +
             Q(in / "bench" / "track.json") + " --bench " + Q(out / "dem.json") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string html = Slurp(rep / "report.html");
  const auto fig = nlohmann::json::parse(Slurp(rep / "report_figures" / "figures.json"));

  // One figure per knob file given (one knob each), each with its table beside it.
  int knob_figs = 0;
  for (std::size_t p = html.find("id=\"fig-knob_"); p != std::string::npos; p = html.find("id=\"fig-knob_", p + 1))
    ++knob_figs;
  EXPECT_EQ(knob_figs, 2);
  EXPECT_THAT(html, HasSubstr("class=\"knob-table\""));
  // The seed spread: its section, figure and chance ratios; verdicts with the null.
  EXPECT_THAT(html, HasSubstr("<section id=\"spread\">"));
  EXPECT_THAT(html, HasSubstr("id=\"fig-spread\""));
  EXPECT_THAT(html, HasSubstr("chance ratio R"));
  EXPECT_THAT(html, HasSubstr("with the null"));
  ASSERT_TRUE(fig.contains("spread"));
  EXPECT_TRUE(fig["spread"]["band"]["chance_ratio"].is_number());
  // The paper series where the paper has the value, and no difference of conditions for Fig. 8a.
  ASSERT_TRUE(fig["drift"].contains("paper"));
  EXPECT_TRUE(fig["drift"]["paper"]["differs"].empty()) << fig["drift"]["paper"].dump();
  EXPECT_NEAR(fig["drift"]["paper"]["y"][80].get<double>(), 1.2, 1e-9);  // z/w = 0.6
  ASSERT_TRUE(fig["repose"].contains("paper"));
  EXPECT_EQ(fig["repose"]["paper"]["value_deg"].get<double>(), 23.0);
  EXPECT_FALSE(fig["repose"]["paper"]["differs"].empty());  // 23 deg is at f = 30 %, 30 rpm
  ASSERT_TRUE(fig["band"].contains("paper"));               // the same 14 cm tumbler
  ASSERT_TRUE(fig["residence"].contains("paper"));
  EXPECT_THAT(html, HasSubstr("id=\"fig-repose\""));
  EXPECT_THAT(html, HasSubstr("nothing: same conditions"));
  // Relative paths only: no absolute path of this machine anywhere in the page or its numbers.
  for (const std::string& text : {html, fig.dump()}) {
    EXPECT_THAT(text, Not(HasSubstr(root.string()))) << "an absolute path";
    EXPECT_THAT(text, Not(HasSubstr(std::string(TUMBLER_TEST_TMP))));
  }
  EXPECT_THAT(html, HasSubstr("in/EXP.h5"));  // below the report's folder: relative
  EXPECT_THAT(html, HasSubstr("in/bench/track.json"));
  EXPECT_THAT(html, HasSubstr("<code>REP.h5"));  // outside it: the file name
  EXPECT_THAT(html, HasSubstr("<code>dem.json"));

  // Moved: the page still loads every image, and its figure links point at files that exist.
  const fs::path moved = root / "moved";
  fs::rename(rep, moved);
  const Browser dom = RunChromium(moved / "report.html", "--dump-dom", root);
  ASSERT_EQ(dom.exit_code, 0) << dom.err;
  EXPECT_EQ(Attr(dom.out, "data-images"), "loaded");
  EXPECT_THAT(ConsoleLines(dom.err), ::testing::IsEmpty());
  std::smatch m;
  const std::regex link("href=\"([^\"#]+\\.pdf)\"");
  int links = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), link); it != std::sregex_iterator(); ++it) {
    EXPECT_TRUE(fs::exists(moved / (*it)[1].str())) << (*it)[1].str();
    ++links;
  }
  EXPECT_GE(links, 8);
  // Every figure, the knob figures included, has structure in the screenshot.
  const int height = std::atoi(Attr(dom.out, "data-doc-height").c_str());
  const auto rects = nlohmann::json::parse(Unescape(Attr(dom.out, "data-figure-rects")));
  const fs::path shot = fs::path(TUMBLER_TEST_TMP) / "browser_report_sendable.png";
  const Browser sc = RunChromium(moved / "report.html", "--screenshot=" + shot.string(), root, std::min(height, 16000));
  ASSERT_EQ(sc.exit_code, 0) << sc.err;
  const auto px = PixelStats(shot, rects, root);
  ASSERT_TRUE(px.is_object());
  for (std::size_t i = 0; i < rects.size(); ++i) {
    EXPECT_GT(px["rects"][i]["std"].get<double>(), 0.02) << "figure " << i << " looks blank";
  }
}

// Negative controls: a page with an undecodable image, a console error and a blank image
// must fail the very checks used above.
TEST_F(BrowserReport, ChecksCatchBrokenImagesConsoleErrorsAndBlankFigures) {
  const fs::path dir = Dir("controls");
  // A valid 1x1 PNG, an invalid one, and a large flat-white PNG.
  const std::string white = std::string(kPython) +
                            " -c \"import numpy as np, matplotlib;"
                            "matplotlib.use('Agg'); import matplotlib.pyplot as plt;"
                            "plt.imsave('" +
                            (dir / "white.png").string() + "', np.ones((300, 400, 3)))\"";
  ASSERT_EQ(std::system(white.c_str()), 0);
  const std::string b64 = [&] {
    // base64 of white.png through the report's own page would be circular: use Python's.
    const fs::path out = dir / "white.b64";
    const std::string cmd = std::string(kPython) +
                            " -c \"import base64,sys;sys.stdout.write("
                            "base64.b64encode(open('" +
                            (dir / "white.png").string() + "','rb').read()).decode())\" > " + Q(out);
    return std::system(cmd.c_str()) == 0 ? Slurp(out) : std::string();
  }();
  ASSERT_FALSE(b64.empty());
  const std::string script = R"(<script>
window.addEventListener('load', function () {
  var imgs = document.images, ok = true, rects = [];
  for (var i = 0; i < imgs.length; i++) {
    if (!imgs[i].complete || imgs[i].naturalWidth === 0) ok = false;
    var r = imgs[i].getBoundingClientRect();
    rects.push([Math.round(r.left), Math.round(r.top + window.scrollY), Math.round(r.width), Math.round(r.height)]);
  }
  document.body.setAttribute('data-images', ok ? 'loaded' : 'broken');
  document.body.setAttribute('data-figure-rects', JSON.stringify(rects));
});
</script>)";
  std::ofstream(dir / "broken.html")
      << "<!DOCTYPE html><html><body data-images=\"pending\"><img src=\"data:image/png;base64,"
         "AAAAnotapng\">"
      << script << "</body></html>";
  std::ofstream(dir / "console.html")
      << "<!DOCTYPE html><html><body><script>console.error('boom');</script></body></html>";
  std::ofstream(dir / "blank.html")
      << "<!DOCTYPE html><html><body style=\"margin:0;background:#fff\" data-images=\"pending\">"
         "<img src=\"data:image/png;base64,"
      << b64 << "\">" << script << "</body></html>";

  const Browser broken = RunChromium(dir / "broken.html", "--dump-dom", dir);
  ASSERT_EQ(broken.exit_code, 0) << broken.err;
  EXPECT_EQ(Attr(broken.out, "data-images"), "broken");

  const Browser console = RunChromium(dir / "console.html", "--dump-dom", dir);
  ASSERT_EQ(console.exit_code, 0) << console.err;
  const auto lines = ConsoleLines(console.err);
  ASSERT_EQ(lines.size(), 1u) << console.err;
  EXPECT_THAT(lines[0], HasSubstr("boom"));

  const Browser blank = RunChromium(dir / "blank.html", "--dump-dom", dir);
  ASSERT_EQ(Attr(blank.out, "data-images"), "loaded");
  const auto rects = nlohmann::json::parse(Unescape(Attr(blank.out, "data-figure-rects")));
  ASSERT_EQ(rects.size(), 1u);
  const fs::path shot = dir / "blank.png";
  ASSERT_EQ(RunChromium(dir / "blank.html", "--screenshot=" + shot.string(), dir, 600).exit_code, 0);
  const auto px = PixelStats(shot, rects, dir);
  ASSERT_TRUE(px.is_object());
  EXPECT_LT(px["rects"][0]["std"].get<double>(), 0.02);  // the check above would fail
  EXPECT_LT(px["rects"][0]["varied"].get<double>(), 0.01);
}

}  // namespace
}  // namespace tumbler::testing
