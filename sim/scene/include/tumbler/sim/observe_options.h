#pragma once
// The choices of the passes and residence observers (observer.h), each a field with the default
// the observers have always used. A scene sets them in [observe] (scene_loader.cpp):
//   passes = true                        (the defaults), or
//   passes = { wall_band = 0.75, tolerance = 0.25, tolerance_radius = "max", bed_depth = 0.3,
//              min_stay = 0.05, min_gap = 0.0, z = "entry", wall = "both", interval = 0.02 }
//   residence = true, or
//   residence = { method = "wall", wall_band = 0.75, tolerance = 0.25, tolerance_radius = "max",
//                 bed_depth = 0.3, min_stay = 0.05, min_gap = 0.0, interval = 0.005 }
// (any subset of the keys; units as in the comments below).
#include <string>

namespace tumbler::sim {

// The radius that scales the solid-body tolerance: the sphere's R_max everywhere, or the
// local slice radius r(z) at the bead's z (omega r(z) is the wall speed there; near the poles
// it is much smaller than omega R_max, so the R_max tolerance is loose there).
enum class ToleranceRadius { kMax, kLocal };
const char* ToString(ToleranceRadius r);  // "max" | "local"

// Which z of a stay a pass is measured at: its first bed sample (entry), the mean over its bed
// samples, or its last bed sample (exit). dz = z(next stay) - z(this stay), the same rule at both.
enum class StayZ { kEntry, kMean, kExit };
const char* ToString(StayZ z);  // "entry" | "mean" | "exit"

// Which stays around a pass must be at the wall (centre within wall_band of it through the whole
// stay): both (the stay before and the stay after the pass), or only the stay after it (the
// paper's "whose centers remain within 0.75 d of the wall after passing through the flowing layer").
enum class WallRule { kBoth, kAfter };
const char* ToString(WallRule w);  // "both" | "after"

struct PassesOptions {
  double wall_band = 0.75;  // in d: centres within this distance of the wall are at the wall (paper)
  double tolerance = 0.25;  // in omega * R (R per tolerance_radius): |v - omega x r| below it =
                            // solid-body rotation
  ToleranceRadius tolerance_radius = ToleranceRadius::kMax;
  double bed_depth = 0.3;   // in R_max: beads deeper below the free surface are in the bed
  double interval = 0.02;   // in T: sampling interval wanted
  double coarsest = 0.05;   // in T: coarser sampling degrades the stays (observe warns)
  double min_stay = 0.05;   // in T: shorter runs of bed samples are not stays
  double min_gap = 0.0;     // in T (0: one flowing sample ends a stay)
  StayZ z = StayZ::kEntry;  // where a stay's z is taken
  WallRule wall = WallRule::kBoth;
  bool IsValid(std::string* why) const;
};

// How the residence observer cuts the tracer's cycles (appendix A).
//  kWall (default): the paper's tracer method. A stay is the time the tracer is SEEN AT THE WALL:
//    its centre within wall_band x (its own diameter) of the wall (the wall view's visibility,
//    render/ visible_depth), whatever its speed; tau_fl is the time away from it until the next
//    stay. (tolerance, tolerance_radius and bed_depth apply to kSolidBody only.)
//  kSolidBody: a stay is the time in the bed anywhere (no wall condition); it ends where the
//    tracer leaves solid-body rotation, which near the surface happens below the free surface.
// Either way tau + tau_fl is one cycle (stay start to stay start).
enum class ResidenceMethod { kWall, kSolidBody };
const char* ToString(ResidenceMethod m);  // "wall" | "solid-body"

struct ResidenceOptions {
  ResidenceMethod method = ResidenceMethod::kWall;
  double wall_band = 0.75;  // in the tracer's diameters (kWall)
  double tolerance = 0.25;  // in omega * R (as for passes)
  ToleranceRadius tolerance_radius = ToleranceRadius::kMax;
  double bed_depth = 0.3;   // in R_max (as for passes)
  double interval = 0.005;  // in T
  double coarsest = 0.02;   // in T
  double min_stay = 0.05;   // in T
  double min_gap = 0.0;     // in T
  bool IsValid(std::string* why) const;
};

}  // namespace tumbler::sim
