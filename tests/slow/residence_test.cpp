// Residence times of the tracer by the paper's method (appendix A, Table II): a d = 3 mm tracer
// in d = 2 mm beads at f = 50 %, tau = the time it is seen at the wall in solid-body rotation,
// tau_fl = the time away from it (the residence observer's default method "wall",
// observe_options.h). The run: scenes.h kHalfFillTracerScene (D = 3 cm, 30 rpm, 3 rotations, the
// tracer started at the wall), shared with closed_loop_test.cpp. Cycles starting before 0.5 T
// (the spin-up) are not used.
//
// RESULTS_PLACEHOLDER
#include <cmath>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "slow/scenes.h"
#include "slow/shared_run.h"
#include "tumbler/core/store.h"

namespace tumbler {
namespace {

constexpr double kT = 2.0;

struct Stat {
  double mean = 0, sd = 0, se = 0;
  int n = 0;
};
Stat StatOf(const std::vector<double>& v) {
  Stat s;
  s.n = static_cast<int>(v.size());
  for (double x : v) s.mean += x / s.n;
  double ss = 0;
  for (double x : v) ss += (x - s.mean) * (x - s.mean);
  s.sd = s.n > 1 ? std::sqrt(ss / (s.n - 1)) : INFINITY;
  s.se = s.sd / std::sqrt(static_cast<double>(s.n));
  return s;
}

struct Tracer {
  Stat tau, tau_fl, cycle;
};

const Tracer& TheTracer() {
  static const Tracer t = [] {
    Tracer out;
    const testing::SharedRun run = testing::GetSharedRun(testing::kHalfFillTracerName, testing::kHalfFillTracerScene);
    const StoreReader rd(run.file);
    const ObservationTable r = rd.ReadTable("residence");
    EXPECT_EQ(r.attributes.at("method"), "wall");
    std::vector<double> tau, fl, cyc;
    for (std::size_t i = 0; i < r.rows(); ++i) {
      if (r.Real("t_begin")[i] < 0.5 * kT) continue;
      tau.push_back(r.Real("tau_over_T")[i]);
      fl.push_back(r.Real("tau_fl_over_T")[i]);
      cyc.push_back(r.Real("cycle_over_T")[i]);
      std::printf("tracer cycle at %.2f s: z %+.4f m, tau/T %.3f, tau_fl/T %.3f\n", r.Real("t_begin")[i],
                  r.Real("z")[i], tau.back(), fl.back());
    }
    out.tau = StatOf(tau);
    out.tau_fl = StatOf(fl);
    out.cycle = StatOf(cyc);
    std::printf("tracer seen at the wall: tau/T = %.3f +- %.3f (sd; se %.3f), tau_fl/T = %.3f +- %.3f (se %.3f), "
                "cycle %.3f +- %.3f, over %d cycles; Table II (D = 14 cm, simulation, 30 rpm): 0.586 +- 0.009, "
                "0.129 +- 0.006 over 27\n",
                out.tau.mean, out.tau.sd, out.tau.se, out.tau_fl.mean, out.tau_fl.sd, out.tau_fl.se, out.cycle.mean,
                out.cycle.sd, out.tau.n);
    return out;
  }();
  return t;
}

TEST(Residence, PLACEHOLDER) { TheTracer(); }

}  // namespace
}  // namespace tumbler
