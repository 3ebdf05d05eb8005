// DEM throughput: particle-steps per second on a settled rotating bed in a sphere,
// the peers' scene (bench/peers/): d = 2 mm, f = 30 %, 15 rpm, dt = 2e-6 s,
// Table I material (k_n from t_c = 1e-4 s, e = 0.87), 10,000 timed steps after a spin-up.
// Prints wall-clock AND CPU-time rates: the machine is shared, so CPU time per core is the
// fairer per-core number when other jobs load the cores.
//   dem_throughput [D_cm ...] [--threads 1,2] [--steps 10000] [--spinup 5000] [--skin 0.2,0.1]
// --skin: neighbour-list skins to compare, in particle diameters (default 0.2 d, the peers').
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "dem_scene.h"

// FNV-1a of the final positions in particle-id order: equal hashes = bitwise equal runs.
static unsigned long long HashById(const tumbler::sim::State& s) {
  const std::vector<double> x = tumbler::sim::GatherById(s, s.x);
  unsigned long long h = 1469598103934665603ULL;
  const auto* b = reinterpret_cast<const unsigned char*>(x.data());
  for (std::size_t k = 0; k < x.size() * sizeof(double); ++k) h = (h ^ b[k]) * 1099511628211ULL;
  return h;
}

int main(int argc, char** argv) {
  std::vector<double> diameters;
  std::vector<int> threads = {1, 2};
  std::vector<double> skins = {0.2};
  long steps = 10000, spinup = 5000;
  for (int a = 1; a < argc; ++a) {
    if (!std::strcmp(argv[a], "--threads") && a + 1 < argc) {
      threads.clear();
      for (char* t = std::strtok(argv[++a], ","); t; t = std::strtok(nullptr, ",")) threads.push_back(std::atoi(t));
    } else if (!std::strcmp(argv[a], "--skin") && a + 1 < argc) {
      skins.clear();
      for (char* t = std::strtok(argv[++a], ","); t; t = std::strtok(nullptr, ",")) skins.push_back(std::atof(t));
    } else if (!std::strcmp(argv[a], "--steps") && a + 1 < argc) {
      steps = std::atol(argv[++a]);
    } else if (!std::strcmp(argv[a], "--spinup") && a + 1 < argc) {
      spinup = std::atol(argv[++a]);
    } else {
      diameters.push_back(std::atof(argv[a]) / 100.0);
    }
  }
  if (diameters.empty()) diameters = {0.04, 0.08};
  std::printf(
      "| D (cm) | grains | skin (d) | threads | steps | wall s | p-steps/s (wall) | per core (wall) | "
      "p-steps/s (CPU) | per core (CPU) | neigh/grain | contacts/grain | rebuilds | "
      "pair/wall/integ/neigh s | peak RSS MB | warnings | x hash |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (double D : diameters) {
    const int n = bench::BedCount(D, 0.30);
    const std::vector<double> x = bench::SettledBed(D, n);
    for (double skin : skins)
      for (int t : threads) {
        tumbler::sim::Model m = bench::SphereModel(D, n, 2e-6);
        m.skin = skin * bench::kD;
        m.omega = 15.0 * 2.0 * std::numbers::pi / 60.0;
        m.execution.threads = t;
        tumbler::sim::ValidateModel(m);
        tumbler::sim::State s = tumbler::sim::MakeState(m, x);
        tumbler::sim::StepN(m, s, spinup);
        s.timing = {};
        const long r0 = s.rebuilds;
        const bench::Clocks c0 = bench::Now();
        tumbler::sim::StepN(m, s, steps);
        const bench::Clocks c1 = bench::Now();
        const double wall = c1.wall - c0.wall, cpu = c1.cpu - c0.cpu;
        const double ps = static_cast<double>(n) * steps;
        const double neigh = static_cast<double>(s.pairs.partner.size()) / n;
        const double contacts = static_cast<double>(tumbler::sim::CountContacts(m, s)) / n;
        std::printf(
            "| %.0f | %d | %.3g | %d | %ld | %.2f | %.2f M | %.2f M | %.2f M | %.2f M | %.2f | %.2f | "
            "%ld | %.2f/%.2f/%.2f/%.2f | %.0f | %lld | %016llx |\n",
            D * 100, n, skin, t, steps, wall, ps / wall / 1e6, ps / wall / t / 1e6, ps / cpu * t / 1e6, ps / cpu / 1e6,
            neigh, contacts, s.rebuilds - r0, s.timing.pair, s.timing.wall, s.timing.integrate, s.timing.neighbor,
            bench::PeakRssMb(), static_cast<long long>(s.warnings.total()), HashById(s));
        std::fflush(stdout);
      }
  }
  return 0;
}
