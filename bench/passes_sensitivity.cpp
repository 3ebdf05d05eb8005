// How much the surface drift Dz(z) depends on the choices the passes observer adds to the
// paper's definition (Sec. III B: "particles in the fixed bed whose centers remain within 0.75 d
// of the tumbler wall after passing through the flowing layer"; observe_options.h): each choice
// varied one at a time from the defaults, all on the same stored run, through the observer
// itself (ObserveStore, the code `tumbler observe` runs). Prints one markdown table: the mean
// dz/d per bin of 1.25 d (the paper's bins) under each variant, the number of passes, and the
// summary the drift tests use, <dz sign(z)>/d over 0.2 w < |z| < 0.8 w with its standard error.
//
// Run:   build/release/bench/passes_sensitivity RUN.h5 [--skip-before SECONDS] [--min-count N]
// RUN.h5: a `tumbler sim` (or imported LIGGGHTS) run with snapshots at T/50 or finer (the passes
// observer's interval). --skip-before: passes whose first stay starts earlier are not used
// (default 0.5 T, the spin-up). Bins with fewer than --min-count passes (default 10) print "-".
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "tumbler/core/error.h"
#include "tumbler/core/geometry.h"
#include "tumbler/core/stats.h"
#include "tumbler/core/store.h"
#include "tumbler/core/tumbler_keys.h"
#include "tumbler/sim/observer.h"

namespace {

using namespace tumbler;
using namespace tumbler::sim;

struct Variant {
  std::string name;
  PassesOptions options;
};

std::vector<Variant> Variants() {
  std::vector<Variant> v;
  auto add = [&](const std::string& name, auto change) {
    PassesOptions o;
    change(o);
    v.push_back({name, o});
  };
  add("default", [](PassesOptions&) {});
  add("wall_band 0.5 d", [](PassesOptions& o) { o.wall_band = 0.5; });
  add("wall_band 1.0 d", [](PassesOptions& o) { o.wall_band = 1.0; });
  add("tolerance 0.15", [](PassesOptions& o) { o.tolerance = 0.15; });
  add("tolerance 0.40", [](PassesOptions& o) { o.tolerance = 0.40; });
  add("tol. radius r(z)", [](PassesOptions& o) { o.tolerance_radius = ToleranceRadius::kLocal; });
  add("min_stay 0.02 T", [](PassesOptions& o) { o.min_stay = 0.02; });
  add("min_stay 0.10 T", [](PassesOptions& o) { o.min_stay = 0.10; });
  add("z mean", [](PassesOptions& o) { o.z = StayZ::kMean; });
  add("z exit", [](PassesOptions& o) { o.z = StayZ::kExit; });
  add("wall after only", [](PassesOptions& o) { o.wall = WallRule::kAfter; });
  add("bed_depth 0.2 R", [](PassesOptions& o) { o.bed_depth = 0.2; });
  add("bed_depth 0.5 R", [](PassesOptions& o) { o.bed_depth = 0.5; });
  return v;
}

double Arg(int argc, char** argv, const std::string& name, double dflt) {
  for (int i = 1; i + 1 < argc; ++i)
    if (argv[i] == name) return std::atof(argv[i + 1]);
  return dflt;
}

int Run(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) == "--help") {
    std::printf("usage: passes_sensitivity RUN.h5 [--skip-before SECONDS] [--min-count N]\n");
    return argc < 2 ? 2 : 0;
  }
  const StoreReader reader(argv[1]);
  const std::optional<TumblerKeys> keys = ReadTumblerKeys(reader.meta());
  if (!keys) throw InputError(std::string(argv[1]) + ": /meta has no tumbler keys");
  const ObserverContext ctx = ObserverContext::FromKeys(*keys, 0.0, {});
  const double T = ctx.period(), d = ctx.particle_diameter;
  const double skip = Arg(argc, argv, "--skip-before", 0.5 * T);
  const int min_count = static_cast<int>(Arg(argc, argv, "--min-count", 10));
  const Tumbler tumbler(ctx.tumbler);
  const double w = SurfaceHalfWidth(tumbler, ctx.level);

  const std::vector<Variant> variants = Variants();
  std::vector<std::unique_ptr<Observer>> obs;
  for (const Variant& v : variants) obs.push_back(MakePassesObserver(ctx, v.options));
  const ObserveRunSummary run = ObserveStore(reader, obs);
  for (const std::string& warn : run.warnings) std::fprintf(stderr, "warning: %s\n", warn.c_str());

  core::BinOptions bo;
  bo.width = 1.25 * d;
  bo.origin = -0.625 * d;  // a bin centred on the equator
  struct Column {
    std::map<long, core::Bin> bins;
    std::size_t passes = 0;
    double pole = 0, pole_se = 0;
    int pole_n = 0;
  };
  std::vector<Column> cols;
  std::map<long, double> centres;
  for (std::size_t k = 0; k < variants.size(); ++k) {
    const ObservationTable& t = run.outputs[k].tables.at(0);
    std::vector<double> z, dz, signed_dz;
    for (std::size_t i = 0; i < t.rows(); ++i) {
      if (t.Real("t_first")[i] < skip) continue;
      z.push_back(t.Real("z")[i]);
      dz.push_back(t.Real("dz")[i]);
      const double a = std::abs(z.back()) / w;
      if (a >= 0.2 && a <= 0.8) signed_dz.push_back(z.back() > 0 ? dz.back() : -dz.back());
    }
    Column c;
    c.passes = z.size();
    for (const core::Bin& b : core::BinByPosition(z, dz, bo)) {
      c.bins[b.index] = b;
      centres[b.index] = b.center;
    }
    c.pole_n = static_cast<int>(signed_dz.size());
    for (double x : signed_dz) c.pole += x / c.pole_n;
    double ss = 0;
    for (double x : signed_dz) ss += (x - c.pole) * (x - c.pole);
    c.pole_se = c.pole_n > 1 ? std::sqrt(ss / (c.pole_n - 1) / c.pole_n) : NAN;
    cols.push_back(c);
  }

  std::printf(
      "Run %s: %s D = %.3g m, f = %.2f, %.3g rpm, d = %.3g m; w = %.4g m; passes from t >= %.3g s; "
      "bins of 1.25 d; mean dz/d (bins with >= %d passes)\n\n",
      argv[1], ToString(ctx.tumbler.shape), 2 * tumbler.max_radius(), ctx.fill, keys->rpm, d, w, skip, min_count);
  std::printf("| z/w |");
  for (const Variant& v : variants) std::printf(" %s |", v.name.c_str());
  std::printf("\n|---|");
  for (std::size_t k = 0; k < variants.size(); ++k) std::printf("---|");
  std::printf("\n");
  for (const auto& [idx, centre] : centres) {
    std::printf("| %+.2f |", centre / w);
    for (const Column& c : cols) {
      const auto it = c.bins.find(idx);
      if (it == c.bins.end() || it->second.count < min_count)
        std::printf(" - |");
      else
        std::printf(" %+.2f |", it->second.mean / d);
    }
    std::printf("\n");
  }
  std::printf("| passes |");
  for (const Column& c : cols) std::printf(" %zu |", c.passes);
  std::printf("\n| <dz sign z>/d, 0.2-0.8 w |");
  for (const Column& c : cols) std::printf(" %+.2f +- %.2f |", c.pole / d, c.pole_se / d);
  std::printf("\n| change vs default, in its SE |");
  for (const Column& c : cols)
    std::printf(" %+.1f |", (c.pole - cols[0].pole) / std::hypot(c.pole_se, cols[0].pole_se));
  std::printf("\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(argc, argv);
  } catch (const tumbler::InputError& e) {
    std::fprintf(stderr, "passes_sensitivity: %s\n", e.what());
    return 2;
  }
}
